title: "PPO: where the time goes"
about: >-
  `benchmarks/ppo_breakdown.py`: each training config's env and PPO built exactly as
  `multilift train` builds them (its thread plan, `make_train_env`, `algorithm_kwargs`);
  after a warm-up rollout and update, PPO iterations are timed and split into the env
  (the batch's `step` with `VecMonitor`), the policy's forward pass during the rollout,
  the rest of the rollout (the buffer, SB3's per-step Python) and the update
  (`PPO.train`); configs interleaved, medians. Run with `NUMBA_NUM_THREADS=1` (so the
  plan gives numba one thread) on the shared 2-core development machine (`nice -n 10`).
