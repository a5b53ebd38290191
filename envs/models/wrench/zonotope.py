"""Zonotope capacity margin by hyperplane shifting (uncoupled tensions, ACTS paper eq. (3)).

A numpy API over numba-compiled cores (:func:`facet_normals_into`, :func:`zonotope_margin`,
:func:`box_distance`): the env's compiled step calls the same functions. The wrench set
of m cables with box tensions is the zonotope
``{W t : t_min <= t <= t_max}`` (the paper's ``sum_j alpha_j dt_j w_j + W t_min``,
``0 <= alpha_j <= 1``). Its public entry point :func:`capacity_margin` is re-exported by
:mod:`multilift.envs.models.wrench`, where users import it.
"""

from __future__ import annotations

from functools import lru_cache
from itertools import combinations

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from multilift.envs.models import JIT as _JIT
from multilift.envs.models.cable_system import FloatArray

_RANK_RTOL = 1e-9  # a column subset or W is rank deficient below this relative size


@nb.njit(**_JIT)
def small_det(a: np.ndarray) -> float:
    """Determinant of a small square matrix (Gaussian elimination, partial pivoting)."""
    n = a.shape[0]
    lu = a.copy()
    det = 1.0
    for c in range(n):
        piv = c
        for r in range(c + 1, n):
            if abs(lu[r, c]) > abs(lu[piv, c]):
                piv = r
        if lu[piv, c] == 0.0:
            return 0.0
        if piv != c:
            for k in range(n):
                lu[c, k], lu[piv, k] = lu[piv, k], lu[c, k]
            det = -det
        det *= lu[c, c]
        for r in range(c + 1, n):
            f = lu[r, c] / lu[c, c]
            for k in range(c, n):
                lu[r, k] -= f * lu[c, k]
    return det


@nb.njit(**_JIT)
def facet_normals_into(W: np.ndarray, subsets: np.ndarray, out: np.ndarray) -> int:
    """Unit normals of the independent column subsets (p, d-1) of W into out; their count.

    d = 3: the cross product; otherwise the generalised cross product (signed cofactors).
    """
    d, m = W.shape
    col = np.empty(m)
    for j in range(m):
        col[j] = np.sqrt(np.sum(W[:, j] ** 2))
    minor = np.empty((d - 1, d - 1))
    normal = np.empty(d)
    count = 0
    for p in range(subsets.shape[0]):
        s = subsets[p]
        if d == 3:
            a0, a1, a2 = W[0, s[0]], W[1, s[0]], W[2, s[0]]
            b0, b1, b2 = W[0, s[1]], W[1, s[1]], W[2, s[1]]
            normal[0] = a1 * b2 - a2 * b1
            normal[1] = a2 * b0 - a0 * b2
            normal[2] = a0 * b1 - a1 * b0
        else:
            for k in range(d):
                r2 = 0
                for r in range(d):
                    if r != k:
                        for c in range(d - 1):
                            minor[r2, c] = W[r, s[c]]
                        r2 += 1
                normal[k] = small_det(minor) * (1.0 if k % 2 == 0 else -1.0)
        size = np.sqrt(np.sum(normal ** 2))
        scale = 1.0
        for c in range(d - 1):
            scale *= col[s[c]]
        if size > _RANK_RTOL * scale:
            for k in range(d):
                out[count, k] = normal[k] / size
            count += 1
    return count


@nb.njit(**_JIT)
def _face_residual(W: np.ndarray, rhs: np.ndarray, free: np.ndarray, state: np.ndarray,
                   tmin: np.ndarray, tmax: np.ndarray) -> float:
    """Residual of one face of the box (state 0: t = tmin, 1: t = tmax, 2: free).

    inf if the free columns are dependent or their least-squares solution leaves the box.
    """
    d = W.shape[0]
    r = rhs.copy()
    cols = np.empty((d, free.shape[0]))
    f = 0
    for a in range(free.shape[0]):
        j = free[a]
        if state[a] == 2:
            cols[:, f] = W[:, j]
            f += 1
        else:
            r -= W[:, j] * (tmin[j] if state[a] == 0 else tmax[j])
    if f > d:
        return np.inf
    q = np.empty((d, f))  # modified Gram-Schmidt: cols = q R
    R = np.zeros((f, f))
    for c in range(f):
        v = cols[:, c].copy()
        size0 = np.sqrt(np.sum(v ** 2))
        for k in range(c):
            R[k, c] = np.sum(q[:, k] * v)
            v -= R[k, c] * q[:, k]
        R[c, c] = np.sqrt(np.sum(v ** 2))
        if not R[c, c] > _RANK_RTOL * size0:
            return np.inf
        q[:, c] = v / R[c, c]
    x = np.empty(f)
    for c in range(f - 1, -1, -1):
        x[c] = np.sum(q[:, c] * r)
        for k in range(c + 1, f):
            x[c] -= R[c, k] * x[k]
        x[c] /= R[c, c]
    c = 0
    for a in range(free.shape[0]):
        if state[a] == 2:
            j = free[a]
            tol = 1e-12 * (1.0 + abs(tmin[j]) + abs(tmax[j]))
            if x[c] < tmin[j] - tol or x[c] > tmax[j] + tol:
                return np.inf
            r -= cols[:, c] * x[c]
            c += 1
    return np.sqrt(np.sum(r ** 2))


@nb.njit(**_JIT)
def box_distance(W: np.ndarray, tmin: np.ndarray, tmax: np.ndarray, w: np.ndarray) -> float:
    """Euclidean distance from w to ``{W t : tmin <= t <= tmax}``, exactly.

    The minimum of ``||W t - w||`` over the box is attained at a point where the columns
    of the tensions strictly inside their bounds are independent (a vertex of the set of
    minimisers), so it is the least of the least-squares residuals over the faces of the
    box with independent free columns that keep their solution in the box. The 3^m faces
    are enumerated: this is for the rank-deficient W of singular configurations only.
    """
    m = W.shape[1]
    rhs = w.copy()
    nfree = 0
    for j in range(m):
        if tmax[j] <= tmin[j]:
            rhs -= W[:, j] * tmin[j]
        else:
            nfree += 1
    free = np.empty(nfree, dtype=np.int64)
    a = 0
    for j in range(m):
        if tmax[j] > tmin[j]:
            free[a] = j
            a += 1
    state = np.zeros(nfree, dtype=np.int64)
    best = np.inf
    while True:
        best = min(best, _face_residual(W, rhs, free, state, tmin, tmax))
        a = 0
        while a < nfree and state[a] == 2:
            state[a] = 0
            a += 1
        if a == nfree:
            break
        state[a] += 1
    scale = 1.0 + np.sqrt(np.sum(w ** 2))
    return best if best > _RANK_RTOL * scale else 0.0


@nb.njit(**_JIT)
def zonotope_margin(W: np.ndarray, tmin: np.ndarray, tmax: np.ndarray, w: np.ndarray,
                    subsets: np.ndarray) -> float:
    """Hyperplane-shifting gamma (see :func:`capacity_margin`) of checked inputs.

    ``subsets`` are the column subsets of size d-1 (:func:`column_subsets`).
    """
    d, m = W.shape
    normals = np.empty((subsets.shape[0], d))
    p = facet_normals_into(W, subsets, normals)
    half = 0.5 * (tmax - tmin)
    center = np.empty(d)
    for r in range(d):
        center[r] = w[r] - np.sum(W[r] * (tmin + half))
    wmax = np.max(np.abs(W)) if m > 0 else 0.0
    gamma, spread_max = np.inf, 0.0
    for k in range(p):
        reach, offset = 0.0, 0.0
        for j in range(m):
            s = abs(np.sum(normals[k] * W[:, j]))
            spread_max = max(spread_max, s)
            reach += s * half[j]
        for r in range(d):
            offset += normals[k, r] * center[r]
        gamma = min(gamma, reach - abs(offset))
    if p == 0 or spread_max <= _RANK_RTOL * wmax:
        gap = box_distance(W, tmin, tmax, w)
        return -gap if gap > 0 else 0.0
    return gamma


def weight_moments(
    W: ArrayLike, w: ArrayLike, char_length: float | None
) -> tuple[FloatArray, FloatArray]:
    """Divide the moment rows of a 6-D wrench matrix and wrench by a length L.

    Args:
        W: Wrench matrix (d, m).
        w: Wrench (d,), N and N m.
        char_length: Characteristic length L (m); ``None`` leaves W and w unchanged.

    Returns:
        ``(W', w')`` with rows 3..5 divided by L, so that a margin in them is in N.

    Raises:
        ValueError: if L is given for d != 6 or is not positive.
    """
    W = np.asarray(W, dtype=float)
    w = np.asarray(w, dtype=float)
    if char_length is None:
        return W, w
    if W.shape[0] != 6 or not char_length > 0:
        raise ValueError(f"char_length={char_length} needs d = 6 and L > 0 (got d={W.shape[0]})")
    scale = np.array([1.0, 1.0, 1.0, 1.0 / char_length, 1.0 / char_length, 1.0 / char_length])
    return W * scale[:, None], w * scale


@lru_cache(maxsize=64)
def column_subsets(m: int, d: int) -> NDArray[np.int64]:
    """Column subsets of size d-1 of m columns (p, d-1), for the facet normals."""
    subsets = np.array(list(combinations(range(m), d - 1)), dtype=np.int64).reshape(-1, d - 1)
    subsets.setflags(write=False)
    return subsets


def facet_normals(W: ArrayLike) -> FloatArray:
    """Unit normals of the hyperplanes spanned by each set of d-1 columns of W.

    Rank-deficient subsets (no unique hyperplane) are skipped. For d = 3 the normal is
    the cross product; otherwise the generalised cross product (signed cofactors).

    Args:
        W: Wrench matrix (d, m).

    Returns:
        Normals (p, d), one per independent subset (sign arbitrary).
    """
    W = np.ascontiguousarray(W, dtype=float)
    d, m = W.shape
    subsets = column_subsets(m, d)
    out = np.empty((len(subsets), d))
    return out[: facet_normals_into(W, subsets, out)]


def capacity_margin(
    W: ArrayLike,
    t_min: float | ArrayLike,
    t_max: float | ArrayLike,
    w_required: ArrayLike,
    *,
    char_length: float | None = None,
) -> float:
    """Capacity margin gamma of the zonotope ``{W t : t_min <= t <= t_max}`` (uncoupled).

    Hyperplane shifting (Gouttefarde and Gosselin; Guay et al.): every set of d-1
    independent columns of W spans a hyperplane with unit normal n; the zonotope's
    facets lie in the two shifted copies ``n^T x = hi(n)`` and ``n^T x = lo(n)`` with
    ``hi/lo = sum_k max/min(n^T w_k t_min_k, n^T w_k t_max_k)``, and

        gamma = min over n of min(hi(n) - n^T w, n^T w - lo(n)).

    Inside the set this is exactly the Euclidean distance from ``w_required`` to the
    boundary. Outside it is minus the largest facet violation (the Guay et al.
    definition): negative, with magnitude at most the distance to the set, equal to it
    when the nearest boundary point lies inside a facet. It is 1-Lipschitz in w and
    ``gamma >= 0`` exactly when w is in the set.

    If W has rank < d (singular configuration) the set has no interior: gamma is 0 on
    the set and minus the Euclidean distance to it elsewhere (:func:`box_distance`).

    Args:
        W: Wrench matrix (d, m), d = 3 (N) or 6 (N, N m).
        t_min: Lower tension bounds, scalar or (m,), N.
        t_max: Upper tension bounds, scalar or (m,), N.
        w_required: Required wrench (d,), N (and N m).
        char_length: For d = 6, a length L (m) by which moments are divided so that
            gamma is in N; ``None`` mixes N and N m (as if L = 1 m).

    Returns:
        gamma, N (positive inside).

    Raises:
        ValueError: on mismatched shapes or ``t_min > t_max`` (or NaN bounds).
    """
    W, w = weight_moments(W, w_required, char_length)
    d, m = W.shape
    tmin, tmax = _as_bounds(t_min, m), _as_bounds(t_max, m)
    if w.shape != (d,):
        raise ValueError(f"w_required has shape {w.shape}, expected ({d},)")
    half = 0.5 * (tmax - tmin)
    if not (half >= 0).all():
        raise ValueError(f"need t_min <= t_max, got t_min={tmin}, t_max={tmax}")
    return float(zonotope_margin(np.ascontiguousarray(W), tmin, tmax, np.ascontiguousarray(w),
                                 column_subsets(m, d)))


def _as_bounds(bound: float | ArrayLike, m: int) -> FloatArray:
    """Tension bounds as an (m,) float array."""
    arr = np.asarray(bound, dtype=float)
    if arr.shape == (m,):
        return np.ascontiguousarray(arr)
    if arr.ndim == 0:
        return np.full(m, float(arr))
    raise ValueError(f"tension bounds have shape {arr.shape}, expected () or ({m},)")
