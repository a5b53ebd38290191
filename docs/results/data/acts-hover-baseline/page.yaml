title: "Baseline: backstepping, ACTS hover"
about: >-
  The ACTS backstepping baseline hovering the load (scenario acts/hover), two seeds,
  rigid-body quadrotors at the shipped defaults. The first results file of the site:
  flown on the shared 2-core development machine.
command: multilift bench --systems acts --scenarios acts/hover --seeds 2 --out results/acts-hover
