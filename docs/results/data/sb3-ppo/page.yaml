title: "PPO: SB3 training steps/s by vector env"
about: >-
  `benchmarks/sb3_ppo.py`: `multilift/ACTS-v1` hover at `thrust_vector` copies in SB3's
  `DummyVecEnv` or multilift's `BatchedVecEnv` (the compiled batch behind SB3's `VecEnv`
  API), `PPO("MlpPolicy")` on the CPU with the rollout split over the copies; after a
  warm-up rollout and update, `learn` is timed and split by a callback into rollout
  collection and updates; "env-only" steps the same vec env with a fixed action and no
  policy. Configurations interleaved, medians. Run with `NUMBA_NUM_THREADS=1` and torch on
  one thread on the shared 2-core development machine (`nice -n 10`).
