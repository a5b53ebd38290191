title: "Soak: a million copy-steps per system"
about: >-
  `benchmarks/soak.py`: per cable system, a million copy-steps through the N = 64 batch,
  every shipped scenario × both MuJoCo fidelities × five action patterns (uniform random,
  bang-bang, finite extremes up to ±3.4e38, sign flips, zero): exceptions, non-finite
  observations or rewards, every episode end by its reason, and the resident memory
  while the batches are built one after the other. Run at `nice -n 19` on one thread of
  the shared 2-core development machine.
