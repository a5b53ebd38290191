"""The benchmark's runs as Ray tasks (``multilift bench --ray [ADDRESS]``).

Each run (system, controller, scenario, seed) is one Ray task of one CPU that calls the
same :func:`~multilift.evaluation.episodes.fly_job` as the local runner, so a run's numbers
do not depend on where it flew; so is each row of the limit experiments
(:func:`~multilift.evaluation.experiments.run_experiments`), through :func:`ray_imap`.
:func:`ray_runs` yields the runs as their tasks finish; the runner journals each at once
(``runs.jsonl``, so ``--resume`` works after an interruption) and writes the files in
the plan's order, as the local runner does.

On a cluster every node needs multilift installed (the same version), and a ``--policy``
path must be readable on every node (a shared file system).
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Sequence
from contextlib import closing
from functools import cache
from typing import Any

import numpy as np

from multilift.evaluation.ray_session import ray_session
from multilift.evaluation.results_io import EpisodeResult


@cache
def _policy_run(source: Any) -> Any:
    """The trained policy of a bench (a ``PolicySource``), loaded once per worker process."""
    return source.load()


def fly_task(job: Any, policy: Any,
             video: bool) -> tuple[EpisodeResult, list[np.ndarray] | None]:
    """The body of a Ray task or a local worker's call: one run, flown in the worker.

    ``policy`` is the bench's ``PolicySource`` (loaded once per worker) or ``None``.
    """
    from multilift.evaluation.episodes import fly_job

    run = _policy_run(policy) if policy is not None and job[1] is None else None
    return fly_job(job, run, video)


def ray_imap(calls: Sequence[tuple[Callable[..., Any], tuple[Any, ...]]], address: str,
             num_cpus: int | None = None) -> Generator[tuple[int, Any], None, None]:
    """Call each ``fn(*args)`` as a Ray task of one CPU; yield ``(index, result)``.

    Results come as their tasks finish, ``index`` being the call's position in ``calls``.
    Tasks not yet finished when the iteration stops (an interruption, a failure) are
    cancelled.

    Args:
        calls: ``(fn, args)`` pairs; ``fn`` must be importable on the workers.
        address: ``"local"`` or a cluster address (:func:`ray_session`).
        num_cpus: CPUs of a local instance (default: every core).

    Raises:
        RuntimeError: if a task failed (its error is chained) or Ray is unreachable.
    """
    if not calls:
        return
    with ray_session(address, num_cpus) as ray:
        tasks: dict[Callable[..., Any], Any] = {}
        refs = {}
        for i, (fn, args) in enumerate(calls):
            task = tasks.setdefault(fn, ray.remote(num_cpus=1)(fn))
            refs[task.remote(*args)] = i
        try:
            while refs:
                ready, _ = ray.wait(list(refs), num_returns=1)
                i = refs.pop(ready[0])
                try:
                    result = ray.get(ready[0])
                except ray.exceptions.RayTaskError as err:
                    fn, args = calls[i]
                    raise RuntimeError(f"{fn.__name__}{args} failed on Ray: "
                                       f"{err.cause!r}") from err
                yield i, result
        finally:
            for ref in refs:
                ray.cancel(ref)


def ray_runs(jobs: Sequence[tuple[Any, bool]], policy: Any, address: str,
             indices: Sequence[int] | None = None, num_cpus: int | None = None,
             ) -> Generator[tuple[int, EpisodeResult, list[np.ndarray] | None], None, None]:
    """Fly benchmark runs as Ray tasks; yield ``(index, result, frames)`` as each finishes.

    Args:
        jobs: ``(job, video)`` pairs, a job being (system, controller, scenario, seed,
            fidelity).
        policy: The bench's ``--policy``, a
            :class:`~multilift.evaluation.policies.PolicySource` with an absolute path
            (loaded in each worker), or ``None``.
        address: ``"local"`` or a cluster address (:func:`ray_session`).
        indices: The index yielded for each job (default: its position).
        num_cpus: CPUs of a local instance (default: every core).

    Raises:
        RuntimeError: if a run failed (its error is chained) or Ray is unreachable.
    """
    index = list(range(len(jobs))) if indices is None else list(indices)
    calls = [(fly_task, (job, policy, video)) for job, video in jobs]
    with closing(ray_imap(calls, address, num_cpus)) as finished:
        for i, (result, frames) in finished:
            yield index[i], result, frames
