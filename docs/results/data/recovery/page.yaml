title: "Recovery from harsh starts"
about: >-
  Each cable system's baselines (ACTS, the cable team of four, the Fly-Crane;
  centralized, decentralized with the states communicated, NC with the others' desired
  states) in 10 s episodes hovering at home from a harsh start drawn from the seed
  (`task.harsh_start`, the distributions in `configs/scenarios/*.yaml`: the load up to
  0.5 m off its target, every body moving at up to 1.5 m/s, quadrotors tilted up to 30°,
  cables slack). Recovered: the load within 5 cm (and the platform within 5°) over the
  last 2 s, no crash; `recovery_time_s` is when the run entered the tolerance for good.
  Rigid-body quadrotors, 100 Hz, flown on the shared 2-core development machine.
command: multilift bench --suite full --scenarios acts/recovery cableteam4/recovery flycrane/recovery --seeds 100 101 102 103 104 105 106 107 108 109 --no-experiments --workers 1 --out results/recovery
metrics:
  - recovered
  - crashed
  - crash_time_s
  - recovery_time_s
  - final_max_position_error_m
  - final_max_attitude_error_deg
