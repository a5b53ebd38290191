title: "Baselines: cable teams of two to eight quadrotors"
about: >-
  `team-backstepping` on `multilift/CableTeam-v1` teams of 2 to 8 quadrotors hovering a
  point load (45° cables, `hover-n8` at 50° so that neighbours keep their distance; each
  start ±2 cm and ±2°), held-out seeds 100–109. The team of two is flown by its pair
  form (the load across the cables' plane moved by the plane's tilt); two cables span a
  plane of forces only, so its capacity margin in the load's 3-D force space cannot be
  positive. Rigid-body quadrotors, 100 Hz, flown on the shared 2-core development machine.
command: multilift bench --controllers team-backstepping --scenarios cableteam/hover-n2 cableteam/hover-n3 cableteam/hover cableteam/hover-n5 cableteam/hover-n6 cableteam/hover-n7 cableteam/hover-n8 --seeds 100 101 102 103 104 105 106 107 108 109 --workers 1 --out results/cableteam-sizes
metrics:
  - success
  - crashed
  - rms_position_error_m
  - max_position_error_m
  - min_capacity_margin
