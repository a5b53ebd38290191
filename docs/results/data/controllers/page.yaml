title: "Speed: the baseline controllers per call"
about: >-
  `benchmarks/controllers.py`: `ACTSBackstepping` on `acts/trig-50hz-noise` and
  `FlyCraneRobustController` on `flycrane/nominal` first fly their scenario in closed loop
  through the benchmark runner's `ControllerPolicy` and record the (measurement,
  reference) pairs; then `compute` is timed on them. First table: one batched call on N
  stacked copies against N single calls (checked equal first). Second table: call by
  call (`perf_counter_ns`) in alternating blocks, the rate one core sustains at the
  median and the 99th percentile, and the share of a core at the paper's outer-loop
  rate; "compute + normalise" adds the action normalisation the runner applies. Run on
  one thread of the shared 2-core development machine (`nice -n 10`).
