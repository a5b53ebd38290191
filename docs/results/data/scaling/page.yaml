title: "Speed: cost growth with team size and batch size"
about: >-
  `benchmarks/scaling.py`: teams of n ACTS quadrotors, one cable each (longer for the team
  of ten, so that neighbours start apart) to a point-mass load that gives each vehicle an
  ACTS one's share, simulated through `CableSimulation` directly at `thrust_vector`,
  100 Hz (6 substeps at 600 Hz), holding the static hover thrusts. First table: one copy
  against `mj_step(nstep=6)` on the same model and state, and N copies stepped by
  `run_substeps_batch` against `mujoco.batch.Batch` with the same threads (raw/ours: 1 =
  no overhead over the physics). Second table: `CableSimulation.reset` beside one
  control step, and the compiled capacity margin of the hover state. Third table: the
  envs' `reset()` beside their `step()`. Run with `NUMBA_NUM_THREADS=1` (the batches on
  one thread) on the shared 2-core development machine (`nice -n 10`).
