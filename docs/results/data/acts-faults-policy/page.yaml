title: "Agent faults: the shared policy beside the decentralized baseline"
about: >-
  The committed parameter-shared policy `acts-hover-shared-ppo` beside
  `backstepping-decentralized` on the hover faults (a motor of quadrotor 0 at 70 % thrust,
  quadrotor 1's own position sensor offset by 3 cm in x, from t = 4 s). The policy's
  observation is the kernel's motion-capture view, which the sensor fault does not
  reach. Flown on the shared 2-core development machine.
command: multilift bench --policy training/policies/acts-hover-shared-ppo --controllers backstepping-decentralized --scenarios acts/fault-motor acts/fault-sensor --seeds 2 --workers 1 --out results/acts-faults-policy
metrics:
  - success
  - crashed
  - rms_position_error_after_fault_m
  - min_capacity_margin_after_fault
  - rms_position_error_m
