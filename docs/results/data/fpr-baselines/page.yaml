title: "Baselines: the Flying Parallel Robot"
about: >-
  Impedance on the wrench observer (motion-capture state) beside the decentralized C-
  and NC-controllers, whose quadrotors see the platform through the paper's virtual
  camera (2 cm, 2° Gaussian noise), on the five FPR scenarios, two seeds. The
  C-controller receives the others' measured legs, the NC-controller assumes the others
  at their desired angles: the C-controller tracks the leg angles better, while NC's
  platform attitude is better because its views of the others' legs are noise-free; the
  camera noise reaches the thrust directions through K^d, so the decentralized rows
  have rotors at their limit (`thrust_saturation_fraction`). `wrench_estimation_error` is the RMS of the force estimate's
  error norm over the run (onset transients included); `rms_contact_force_error_n` the
  RMS of (force − 5 N) over the second half of `fpr/contact`. In `fpr/external-wrench`
  the platform yields by (K^d)⁻¹ τ_e on purpose (impedance, not rejection). Rigid-body
  quadrotors, flown on the shared 2-core development machine.
command: multilift bench --suite full --systems fpr --seeds 2 --workers 1 --out results/fpr
metrics:
  - success
  - rms_position_error_m
  - rms_attitude_error_deg
  - rms_angle_error_deg
  - wrench_estimation_error
  - rms_contact_force_error_n
  - thrust_saturation_fraction
