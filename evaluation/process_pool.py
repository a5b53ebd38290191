"""The benchmark's runs and experiment rows in local worker processes (``bench --workers``).

Each call runs in one of ``workers`` processes (started fresh, ``spawn``), which load the
kernels the parent compiled from the on-disk cache; a run's numbers are those it gives
in the parent (the same :func:`~multilift.evaluation.runner.fly_job`), only the wall time
changes. Results come back as each call finishes, with the call's index, as
:func:`~multilift.evaluation.ray_bench.ray_imap` yields them.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterator, Sequence
from typing import Any


def _indexed_call(item: tuple[int, Callable[..., Any], tuple[Any, ...]]) -> tuple[int, Any]:
    """The body of a worker's task: ``(index, fn(*args))``."""
    i, fn, args = item
    return i, fn(*args)


def pool_imap(calls: Sequence[tuple[Callable[..., Any], tuple[Any, ...]]], workers: int,
              ) -> Iterator[tuple[int, Any]]:
    """Call each ``fn(*args)`` in a pool of ``workers`` processes; yield ``(index, result)``.

    Results come as their calls finish, ``index`` being the call's position in ``calls``.
    When the iteration stops early (an interruption, a failure), the workers are
    terminated. A call's exception is raised here.

    Args:
        calls: ``(fn, args)`` pairs; ``fn`` must be importable (a module's function).
        workers: Processes (at most one per call is started).
    """
    if not calls:
        return
    ctx = multiprocessing.get_context("spawn")
    items = [(i, fn, args) for i, (fn, args) in enumerate(calls)]
    with ctx.Pool(min(workers, len(items))) as pool:  # leaving it terminates the workers
        yield from pool.imap_unordered(_indexed_call, items, chunksize=1)
