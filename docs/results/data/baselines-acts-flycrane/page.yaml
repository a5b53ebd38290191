title: "Baselines: the papers' ACTS and Fly-Crane studies"
about: >-
  The ACTS backstepping baseline in the paper's simulation study (the trigonometric
  reference at 200, 50 and 30 Hz, with and without ±1 mm / ±1° noise, 150 Hz motion
  capture and 5 ms latency; and with the nominal load 1 % light), and the Fly-Crane's
  robust kinematic controller (k_q = 0.38, k_R = 15) in the paper's four experiments
  (nominal, cable lengths +10 %, a +1.7 N per axis low-level disturbance, a fast
  trajectory), motion capture 120 Hz / 5 ms / ±1 mm / ±0.25°. Errors are RMS over the
  whole run; `l2_gain_after_1s` is ‖e_q‖/‖w‖ after the first second (eq. (15) read in
  the sense of the proof's eq. (30)), to compare with the γ of `multilift tune`.
  Flown on the shared 2-core development machine.
command: multilift bench --suite full --controllers backstepping robust-kinematic --scenarios acts/trig-200hz acts/trig-50hz acts/trig-50hz-noise acts/trig-30hz-noise acts/mass-error flycrane/nominal flycrane/cable-error flycrane/disturbance flycrane/fast --seeds 2 --workers 1 --out results/baselines
metrics:
  - success
  - rms_position_error_m
  - max_position_error_m
  - rms_angle_error_deg
  - rms_attitude_error_deg
  - min_capacity_margin
  - l2_gain_after_1s
