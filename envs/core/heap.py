"""Give the C heap's free memory back to the operating system after a batch is closed.

A batch of N copies allocates N MuJoCo ``MjData`` arenas (about 0.6 MB per ACTS copy)
from the C heap. After glibc has freed one large block that it had mapped, it raises its
mmap threshold and serves later large blocks from the heap; when those are freed the
memory stays with the process. A process that builds and closes batches in a loop (a
sweep, ``benchmarks/soak.py``) then grows by the size of each batch, although nothing is
alive: measured here, 4.3 MB per 8-copy ACTS batch built and closed. A closed batch is
freed only by Python's cycle collector (its copies and its kernel refer to each other), so
:func:`release_free_heap` first collects, then asks glibc for ``malloc_trim(0)``; on other
C libraries it only collects. The full collection is the cost: about 0.11 s at close in a
process with torch loaded (320k objects), where building the batch takes 0.04 s (8
copies) to 0.32 s (64); only a full one frees the batches (a young-generation collection
left the loop growing as before).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
from functools import cache
from typing import Any


@cache
def _libc() -> Any:
    """glibc, where the process runs on it; else None."""
    name = ctypes.util.find_library("c")
    if name is None:
        return None
    try:
        libc = ctypes.CDLL(name)
        return libc if hasattr(libc, "malloc_trim") else None
    except OSError:
        return None


def release_free_heap() -> bool:
    """Free unreachable objects, then return the C heap's free pages (glibc ``malloc_trim(0)``).

    Returns:
        Whether glibc was asked (False on other C libraries).
    """
    gc.collect()
    libc = _libc()
    if libc is None:
        return False
    libc.malloc_trim(0)
    return True
