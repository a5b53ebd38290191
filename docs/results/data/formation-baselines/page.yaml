title: "Baselines: bearing formations, the gradient controller beside the MPC"
about: >-
  The bearing-gradient controller beside the paper's formation MPC on every formation
  scenario of the full suite, three seeds, 0.5° bearing and 2 cm range noise. Converged
  (`convergence_time_s`): the RMS bearing error per edge of the true state below 0.05
  (about 2.9°); `fov_violations` counts control periods with a sensing edge outside its
  observer's camera cone (– without a camera). In `fov-turn-fixed` agent i is held to
  place i of the ring, and random starts put the agents in the wrong cyclic order about
  their centroid, so reaching the goal means agents passing each other; with the places
  assigned from the start (`fov-turn`, the same starts) there is nothing to pass. In
  `singularity` (minimally rigid) the goal passes through a configuration where the
  bearing rigidity matrix loses rank. Flown on the shared 2-core development machine.
command: multilift bench --suite full --systems formation --seeds 3 --workers 1 --out results/formation
metrics:
  - success
  - crashed
  - convergence_time_s
  - final_bearing_error
  - fov_violations
  - min_distance_m
  - effort
