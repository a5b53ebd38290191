"""A thread plan for training: numba's and torch's threads that never oversubscribe.

The env batch steps in numba's OpenMP threads and the policy update runs in torch's;
they alternate, but each pool spins or holds its threads, and on a small or busy machine
two full pools cost 4-16x (measured on the 2-core development machine: about 105 PPO
steps/s with default threads against 1,400-1,700 with one thread each). The plan: torch
gets one thread (the MLP update is small), numba gets the cores left after one for the
main Python thread, at most one per 8 copies (OpenMP's short spin is set by
:mod:`multilift.envs.sim`); from :data:`LARGE_BATCH_PER_CORE` copies per core on, numba
gets every core: the batch's step then takes most of a rollout and the main thread only
waits for it (the batch still steps serially whenever that is faster,
:mod:`multilift.envs.core.batch_threads`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

#: Copies per core from which the env batch gets every core.
LARGE_BATCH_PER_CORE = 256


@dataclass(frozen=True)
class ThreadPlan:
    """Threads for the env batch (numba) and for the policy (torch)."""

    cores: int
    numba_threads: int
    torch_threads: int
    source: str

    def describe(self) -> str:
        """One line saying what was chosen and why."""
        return (f"thread plan ({self.source}): {self.cores} cores usable, numba "
                f"{self.numba_threads} thread(s) for the env batch, torch "
                f"{self.torch_threads} for the policy")


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity where the OS tells it)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def plan_threads(n_envs: int) -> ThreadPlan:
    """The plan for a batch of ``n_envs`` copies; ``MULTILIFT_THREADS=a,b`` overrides it."""
    cores = usable_cores()
    override = os.environ.get("MULTILIFT_THREADS")
    if override:
        try:
            numba_threads, torch_threads = (int(x) for x in override.split(","))
        except ValueError:
            raise ValueError(f"MULTILIFT_THREADS={override!r} must be 'numba,torch', e.g. "
                             "'2,1'") from None
        return ThreadPlan(cores, max(1, numba_threads), max(1, torch_threads),
                          "MULTILIFT_THREADS")
    spare = cores if n_envs >= LARGE_BATCH_PER_CORE * cores else cores - 1
    numba_threads = max(1, min(spare, n_envs // 8))
    return ThreadPlan(cores, numba_threads, 1, "automatic")


def apply_thread_plan(plan: ThreadPlan) -> None:
    """Set the thread counts (numba's within what it was started with)."""
    import numba
    import torch

    # numba.config sets its names at run time; its stub lacks NUMBA_NUM_THREADS.
    started = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]
    numba.set_num_threads(min(plan.numba_threads, started))
    torch.set_num_threads(plan.torch_threads)
