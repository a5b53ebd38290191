title: "Export: inference latency per action, onnxruntime beside SB3 and torch"
about: >-
  `benchmarks/export_latency.py`: every committed policy exported to ONNX
  (`multilift export`), one action at a time (batch 1, one thread each) on one
  observation of its env: onnxruntime on the ONNX file, stable-baselines3's
  `predict(obs, deterministic=True)` and the exported torch module's forward, interleaved
  repeat by repeat, medians; the last column is the largest difference between
  onnxruntime's and SB3's action. Run on one thread of the shared 2-core development
  machine (`nice -n 10`), whose other jobs change the absolute times: the paths ran
  interleaved, so their ratios hold better.
