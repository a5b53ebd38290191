"""MuJoCo layer: scene building (MjSpec), the compiled substep loop, the simulation object."""

import os

from multilift.envs.sim.gl import configure_headless_gl

# The batched kernels run in numba's OpenMP threads. GNU OpenMP's default is to spin for
# a long time after each parallel region, which stalls a step by ~15 ms when other
# processes compete for the cores; a short spin keeps ~90 % of the quiet-machine speed
# (benchmarks/threads.py). Only a default: a user's wait policy or spin count wins.
# Whether a batch step runs threaded at all is decided per call by
# multilift.envs.core.batch_threads (MULTILIFT_BATCH_THREADS, default "auto").
if "OMP_WAIT_POLICY" not in os.environ:
    os.environ.setdefault("GOMP_SPINCOUNT", "10000")

# Before any module of this package imports mujoco: MUJOCO_GL is read at import time.
configure_headless_gl()
