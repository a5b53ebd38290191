"""Compiled arithmetic in numpy's order, so that numba code gives numpy's numbers bit for bit.

Floating-point sums depend on their order. numpy's ``np.sum`` adds pairwise (eight running
sums per block of 128, blocks halved recursively), its reductions along a short axis
(``norm(axis=-1)`` of 3-vectors) add one term after the other; a compiled kernel that
replaces numpy code without changing its numbers must add in the same order. These are
those orders, for numba kernels on plain arrays (no MuJoCo).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from multilift.envs.models import JIT

#: numpy's ``PW_BLOCKSIZE``: runs up to this long are summed without halving.
PAIRWISE_BLOCK = 128
_LARGEST = 1.7976931348623157e308  # np.finfo(np.float64).max


@nb.njit(inline="always", **JIT)
def norm3(x: float, y: float, z: float) -> float:
    """|(x, y, z)| as numpy's ``norm(axis=-1)`` sums: one term after the other."""
    return np.sqrt((x * x + y * y) + z * z)


@nb.njit(**JIT)
def pairwise_sum(a: np.ndarray, start: int, n: int) -> float:
    """The sum of ``a[start: start + n]`` (1-D, contiguous) as numpy's ``np.sum`` adds.

    numpy splits a run longer than 128 into two halves (the first a multiple of 8 long),
    sums each and adds the two; that recursion runs here on an explicit stack (numba's
    cache cannot load a kernel that calls a recursive function).
    """
    if n <= PAIRWISE_BLOCK:
        return _pairwise_block(a, start, n)
    seg = np.empty((128, 3), dtype=np.int64)  # (start, length, halves pushed): depth < 64
    vals = np.empty(128)
    seg[0, 0], seg[0, 1], seg[0, 2] = start, n, 0
    top, count = 0, 0
    while top >= 0:
        first, length, pushed = seg[top, 0], seg[top, 1], seg[top, 2]
        half = length // 2
        half -= half % 8
        if length <= PAIRWISE_BLOCK:
            vals[count] = _pairwise_block(a, first, length)
            count += 1
            top -= 1
        elif pushed < 2:  # push the first half, then the second
            seg[top, 2] = pushed + 1
            top += 1
            seg[top, 0] = first if pushed == 0 else first + half
            seg[top, 1] = half if pushed == 0 else length - half
            seg[top, 2] = 0
        else:  # both halves summed: add them
            count -= 1
            vals[count - 1] = vals[count - 1] + vals[count]
            top -= 1
    return vals[0]


@nb.njit(**JIT)
def _pairwise_block(a: np.ndarray, start: int, n: int) -> float:
    """A run of at most 128 summed as numpy does: eight running sums, a tree, the rest."""
    if n < 8:
        res = -0.0
        for i in range(start, start + n):
            res += a[i]
        return res
    r = np.empty(8)
    for j in range(8):
        r[j] = a[start + j]
    i = 8
    while i < n - n % 8:
        for j in range(8):
            r[j] += a[start + i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += a[start + i]
        i += 1
    return res


@nb.njit(inline="always", **JIT)
def nan_to_num1(x: float) -> float:
    """``np.nan_to_num`` of one number: NaN to 0, +-inf to the largest finite float."""
    if np.isnan(x):
        return 0.0
    if np.isinf(x):
        return _LARGEST if x > 0 else -_LARGEST
    return x


@nb.njit(inline="always", **JIT)
def nan_min(a: float, b: float) -> float:
    """min(a, b) that keeps NaN, as numpy's ``min``."""
    if np.isnan(a) or np.isnan(b):
        return np.nan
    return a if a <= b else b
