"""The benchmark's runs and experiment rows in local worker processes (``bench --workers``).

Each call runs in one of ``workers`` processes (started fresh, ``spawn``), which load the
kernels the parent compiled from the on-disk cache; a run's numbers are those it gives
in the parent (the same :func:`~multilift.evaluation.episodes.fly_job`), only the wall time
changes. :func:`start_pool` returns once every worker has imported the package and warmed
its kernels, so that a progress bar started after it times only the calls.
:func:`pool_imap` yields results as each call finishes, with the call's index, as
:func:`~multilift.evaluation.ray_bench.ray_imap` does.
"""

from __future__ import annotations

import multiprocessing
import threading
from collections.abc import Callable, Generator, Sequence
from multiprocessing.pool import Pool
from typing import Any

from multilift.evaluation.kernel_warmup import WarmSpec, warm_kernels

#: Longest wait (s) for the workers to start and load their kernels from the cache.
START_TIMEOUT_S = 600


def _indexed_call(item: tuple[int, Callable[..., Any], tuple[Any, ...]]) -> tuple[int, Any]:
    """The body of a worker's task: ``(index, fn(*args))``."""
    i, fn, args = item
    return i, fn(*args)


def _ready_worker(specs: Sequence[WarmSpec], barrier: Any) -> None:
    """A worker's start: warm the kernels of ``specs`` (from the cache), then wait for all."""
    warm_kernels(specs, stream=None)
    barrier.wait()


def start_pool(workers: int, specs: Sequence[WarmSpec] = ()) -> Pool:
    """``workers`` processes, returned when each has warmed the kernels of ``specs``.

    Raises:
        RuntimeError: the workers were not ready within :data:`START_TIMEOUT_S`.
    """
    ctx = multiprocessing.get_context("spawn")
    barrier = ctx.Barrier(workers + 1)
    pool = ctx.Pool(workers, initializer=_ready_worker, initargs=(list(specs), barrier))
    try:
        barrier.wait(timeout=START_TIMEOUT_S)
    except threading.BrokenBarrierError:
        pool.terminate()
        raise RuntimeError(f"the {workers} bench workers were not ready within "
                           f"{START_TIMEOUT_S} s; try --workers 1") from None
    return pool


def pool_imap(calls: Sequence[tuple[Callable[..., Any], tuple[Any, ...]]], workers: int,
              pool: Pool | None = None) -> Generator[tuple[int, Any], None, None]:
    """Call each ``fn(*args)`` in worker processes; yield ``(index, result)`` as they finish.

    ``index`` is the call's position in ``calls``. When the iteration stops (the end, an
    interruption, a failure) the workers are terminated. A call's exception is raised here.

    Args:
        calls: ``(fn, args)`` pairs; ``fn`` must be importable (a module's function).
        workers: Processes to start when no ``pool`` is given (at most one per call).
        pool: A pool from :func:`start_pool` to use (and terminate at the end).
    """
    if not calls:
        return
    items = [(i, fn, args) for i, (fn, args) in enumerate(calls)]
    pool = pool if pool is not None else start_pool(min(workers, len(items)))
    with pool:  # leaving it terminates the workers
        yield from pool.imap_unordered(_indexed_call, items, chunksize=1)
