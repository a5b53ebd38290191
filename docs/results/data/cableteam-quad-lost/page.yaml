title: "Loss of a quadrotor: cable teams of four and six"
about: >-
  A `multilift/CableTeam-v1` team hovers with a point load at 3 m; one quadrotor, drawn
  per episode (`fault_quadrotor`), loses all thrust at a time drawn in 3–6 s
  (`fault_time_s`) and hangs from its cable. Before the flight the wrench analysis gives
  the live team, with that dead weight, a capacity margin with its cables spread evenly
  (`gamma_after_fault_static_n`) and at the home shape
  (`gamma_after_fault_home_shape_n`). `team-backstepping-informed` is told of the loss
  at the next control period (the live team's minimum-norm tensions, the dead cable as a
  known force, tensions kept at 0.5 N or more, thrust lift first, the live cables spread
  evenly in 2 s). Success: no crash over the 10 s episode. Rigid-body quadrotors, 100 Hz,
  flown on the shared 2-core development machine.
command: multilift bench --scenarios cableteam4/fault-quad-lost cableteam6/fault-quad-lost --controllers team-backstepping team-backstepping-decentralized team-backstepping-informed --seeds 100 101 102 103 104 105 106 107 108 109 --workers 1 --out results/cableteam-quad-lost
metrics:
  - success
  - fault_time_s
  - crash_time_s
  - rms_position_error_after_fault_m
  - gamma_after_fault_static_n
  - gamma_after_fault_home_shape_n
  - min_tension_n
