"""How the batch runs its copies' compiled steps: in threads, serially, or either, timed.

On a machine of its own the batch's numba ``prange`` over copies runs about twice as fast
on 2 cores as one thread. When other processes compete for the cores, a parallel region
waits for its slowest thread, which the scheduler may have taken off its core: then each
call can cost milliseconds more than the same copies stepped one after the other in the
calling thread (``benchmarks/threads.py``). So the default (``auto``) times both: it runs
the faster so far, measures each call (seconds per copy-step, a moving average), and
tries the other again every :data:`PROBE_EVERY` calls, so it follows the load as it comes
and goes. Either way every copy is stepped by the same compiled code: the results are the
same bit for bit.

Parallel regions use dynamic scheduling, :data:`DEFAULT_CHUNK` copies at a time
(``numba.parallel_chunksize``), so a thread that keeps its core takes over the work of
one that lost it, instead of each thread owning a fixed half.

Environment variables (read when a batch is built):

- ``MULTILIFT_BATCH_THREADS``: ``auto`` (default), ``parallel`` or ``serial``;
- ``MULTILIFT_BATCH_CHUNK``: copies per scheduling chunk (0: numba's static split).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import numba as nb
import numpy as np

MODES = ("auto", "parallel", "serial")
#: Copies per dynamic-scheduling chunk of a parallel region.
DEFAULT_CHUNK = 1
#: In ``auto`` mode, calls between two tries of the mode not in use.
PROBE_EVERY = 32
_ALPHA = 0.25  # weight of a new measurement in the moving average

StepFn = Callable[[np.ndarray, np.ndarray, int], int]


class BatchScheduler:
    """Chooses, per call, between the serial and the parallel compiled step of N copies.

    Args:
        mode: ``auto``, ``parallel`` or ``serial`` (default: ``MULTILIFT_BATCH_THREADS``).
        chunk: Copies per dynamic chunk, 0 for static scheduling (default:
            ``MULTILIFT_BATCH_CHUNK``, else :data:`DEFAULT_CHUNK`).

    Raises:
        ValueError: an unknown mode or a negative chunk.
    """

    def __init__(self, mode: str | None = None, chunk: int | None = None) -> None:
        mode = os.environ.get("MULTILIFT_BATCH_THREADS", "auto") if mode is None else mode
        if mode not in MODES:
            raise ValueError(f"MULTILIFT_BATCH_THREADS={mode!r} must be one of {list(MODES)}")
        if chunk is None:
            chunk = int(os.environ.get("MULTILIFT_BATCH_CHUNK", DEFAULT_CHUNK))
        if chunk < 0:
            raise ValueError(f"MULTILIFT_BATCH_CHUNK={chunk} must be >= 0")
        self.mode, self.chunk = mode, chunk
        #: Moving averages of seconds per copy-step: serial, parallel (NaN: not yet timed).
        self.cost = [float("nan"), float("nan")]
        #: Calls made in each mode (serial, parallel).
        self.calls = [0, 0]
        self._since_probe = 0

    def _parallel(self, fn: StepFn, rows: np.ndarray, desc: np.ndarray, steps: int) -> int:
        if self.chunk == 0:
            return int(fn(rows, desc, steps))
        with nb.parallel_chunksize(self.chunk):
            return int(fn(rows, desc, steps))

    def choose(self) -> int:
        """The mode of the next call: 0 serial, 1 parallel."""
        if self.mode != "auto":
            return int(self.mode == "parallel")
        for m in (1, 0):  # time each mode twice before choosing (the first call warms up)
            if self.calls[m] < 2:
                return m
        best = int(self.cost[1] <= self.cost[0])
        if self._since_probe >= PROBE_EVERY:
            return 1 - best
        return best

    def run(self, serial: StepFn, parallel: StepFn, rows: np.ndarray, desc: np.ndarray,
            steps: int) -> int:
        """Step copies ``rows`` by ``serial`` or ``parallel`` (same signature and results)."""
        if steps == 0:  # a read only: no physics, not worth a parallel region
            return int(serial(rows, desc, steps))
        m = self.choose()
        t0 = time.perf_counter()
        status = self._parallel(parallel, rows, desc, steps) if m else int(
            serial(rows, desc, steps))
        cost = (time.perf_counter() - t0) / rows.shape[0]
        if self.mode == "auto":
            old = self.cost[m]
            self.cost[m] = cost if self.calls[m] < 2 or old != old else (
                old + _ALPHA * (cost - old))
            best = int(self.cost[1] <= self.cost[0])
            self._since_probe = 0 if m != best else self._since_probe + 1
        self.calls[m] += 1
        return status

    @property
    def using(self) -> str:
        """The mode in use between probes (``serial`` or ``parallel``)."""
        if self.mode != "auto" or min(self.calls) < 2:
            return ("serial", "parallel")[self.choose()]
        return ("serial", "parallel")[int(self.cost[1] <= self.cost[0])]
