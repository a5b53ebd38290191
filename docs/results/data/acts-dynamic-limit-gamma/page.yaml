title: "The wrench-aware shaper in the ACTS dynamic limit"
about: >-
  `backstepping-gamma` (a share of the way to the cone whose axis follows the
  reference's apparent gravity, the share rising as the fixed shape's γ falls, its
  filter's acceleration gated by the margin of what backstepping will ask, and
  backstepping's feedback giving way to a 2 N thrust reserve per quadrotor so that the
  rotors can still turn it) in the dynamic-limit experiment; backstepping's rows are on the page of the limit
  experiments. Rigid-body quadrotors, flown on the shared 2-core development machine.
command: multilift bench --suite full --experiments acts/dynamic-limit --controllers backstepping-gamma --workers 1 --out results/acts-dynamic-limit-gamma
