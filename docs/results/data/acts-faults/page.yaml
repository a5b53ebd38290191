title: "Agent faults: the ACTS baselines"
about: >-
  The ACTS backstepping baseline, centralized, decentralized (the states communicated)
  and NC (the others' desired states), under the scenarios' faults from t = 4 s
  (`faults` in `configs/scenarios/acts.yaml`): a motor of quadrotor 0 at 70 % thrust
  (fault-motor), quadrotor 0's thrust lost (fault-quad-lost), every communication link
  lost for 4 s on the 50 Hz trigonometric reference (fault-comm), quadrotor 1's own
  position sensor offset by 3 cm in x (fault-sensor). The `*_after_fault` metrics are
  taken from the fault on. Comm and sensor faults act on the agents' own links and
  sensors, so the centralized baseline (motion capture) does not see them. Flown on the
  shared 2-core development machine.
command: multilift bench --scenarios acts/fault-motor acts/fault-quad-lost acts/fault-comm acts/fault-sensor --controllers backstepping backstepping-decentralized backstepping-nc --seeds 2 --workers 1 --out results/acts-faults
metrics:
  - success
  - crashed
  - crash_time_s
  - rms_position_error_after_fault_m
  - min_capacity_margin_after_fault
  - rms_position_error_m
  - thrust_saturation_fraction
