title: "Speed: env steps against raw MuJoCo, batches and backends"
about: >-
  `benchmarks/env_step.py`: a single env against raw `mj_step` on the same model
  (env/raw: the time of the raw MuJoCo steps over the time of the env steps, 1 = no
  overhead; spread: (max − min) / median of the env rate over the repeats), with the
  capacity margin computed inside the compiled step off and on; the batched vector env
  against raw `mujoco.batch.Batch`; and every backend side by side at the same batch
  sizes (the analytic backend beside the MuJoCo fidelities). Run on one thread
  (`NUMBA_NUM_THREADS=1`) of the shared 2-core development machine, whose other jobs
  change the absolute rates: the ratios are measured side by side.
