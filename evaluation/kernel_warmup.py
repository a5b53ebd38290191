"""Warm the compiled step kernels before the benchmark's runs are flown and timed.

The first env step after an install compiles the JIT kernels (the step kernel, the
capacity margin, the controller coordinates; :mod:`multilift.envs.core.step_kernel`) and
caches them on disk; later processes load them from the cache in seconds. The benchmark
warms them here, one short env per system, and says so, so that its progress bar and ETA
count only the runs.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from typing import Any, TextIO

import gymnasium as gym
import numpy as np

#: Wall time (s) the compile usually takes after an install, on 2 free cores: the five
#: systems' kernels took 85 s of CPU on a cold cache (115 s before the step kernel was split
#: into variants compiled at first use; both measured at the same load); later benches
#: load the kernels from the on-disk cache.
TYPICAL_COMPILE_S = 85

#: What one system's warm env needs: (system, Gymnasium id, action level, scenario, kwargs).
WarmSpec = tuple[str, str, str, Any, dict[str, Any]]


def warm_kernels(specs: Sequence[WarmSpec], stream: TextIO | None = sys.stderr) -> float:
    """Make, reset and step once an env of each system, compiling (or loading) its kernels.

    Args:
        specs: One entry per system to warm (the first run of each system in the bench).
        stream: Where to say what it does and how long it took (``None``: silent).

    Returns:
        The wall time it took (s).
    """
    if not specs:
        return 0.0
    names = ", ".join(spec[0] for spec in specs)
    if stream is not None:
        print(f"bench: compiling the kernels of {names} (the first bench after an install: "
              f"usually about {TYPICAL_COMPILE_S} s on 2 free cores, longer under load; later "
              "benches load them from the cache in seconds)...", file=stream, flush=True)
    t0, cpu0 = time.perf_counter(), time.process_time()
    for _, env_id, level, scenario, kwargs in specs:
        env = gym.make(env_id, scenario=scenario, action_level=level, **kwargs)
        env.reset(seed=0)
        env.step(np.zeros(env.action_space.shape, dtype=env.action_space.dtype))
        env.close()
    wall = time.perf_counter() - t0
    if stream is not None:
        print(f"bench: kernels ready in {wall:.0f} s ({time.process_time() - cpu0:.0f} s of "
              "CPU)", file=stream, flush=True)
    return wall
