title: "Speed: where a Fly-Crane env step goes"
about: >-
  `benchmarks/profile_step.py --system flycrane --no-cprofile`: FlyCrane-v1 at its
  `velocity` level, `rigid_body`, hover, 100 Hz (6 substeps); each stage called in chunks
  on the present state with no profiler (medians over the repeats), as on
  [the ACTS page](profile-step.md). Run on one thread of the shared 2-core development
  machine (`nice -n 10`).
