title: "The ACTS limit experiments: wrench limit and dynamic limit"
about: >-
  The ACTS paper's two limit studies flown by backstepping. Wrench limit (the paper's
  validation): for loads 1.15 to 2.15 kg, θ of the symmetric configuration is raised
  slowly (25° to 85° over 90 s) until the load strays 5 cm or a cable 3° from the
  reference; `theta_crash_deg` beside θ(γ = 0) of the wrench analysis, the best γ of any
  symmetric shape (`max_gamma_n`) and the paper's
  values. Dynamic limit: a 0.65 kg load on a lateral sinusoid of 0.5 m amplitude whose
  peak acceleration is raised until the load strays 0.3 m, from three cable angles;
  beside the capacity margin at failure and what the wrench analysis allows for the
  best tilted cone (`best_gamma_at_*_n`, `analysis_limit_m_s2`). Rigid-body quadrotors,
  flown on the shared 2-core development machine.
command: multilift bench --suite full --experiments acts/wrench-limit acts/dynamic-limit --controllers backstepping --workers 1 --out results/acts-limits
