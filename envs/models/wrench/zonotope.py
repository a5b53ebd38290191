"""Zonotope capacity margin by hyperplane shifting (uncoupled tensions, ACTS seed eq. (3)).

Pure numpy/scipy. The wrench set of m cables with box tensions is the zonotope
``{W t : t_min <= t <= t_max}`` (the seed's ``sum_j alpha_j dt_j w_j + W t_min``,
``0 <= alpha_j <= 1``). Its public entry point :func:`capacity_margin` is re-exported by
:mod:`multilift.envs.models.wrench`, where users import it.
"""

from __future__ import annotations

from functools import lru_cache
from itertools import combinations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import lsq_linear

from multilift.envs.models.cable_system import FloatArray

_RANK_RTOL = 1e-9  # a column subset or W is rank deficient below this relative size
_ROLL1, _ROLL2 = np.array([1, 2, 0]), np.array([2, 0, 1])  # cross product index shifts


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
def _subsets(m: int, d: int) -> tuple[NDArray[np.int64], NDArray[np.int64], FloatArray]:
    """Column subsets of size d-1, row deletions and cofactor signs for normals."""
    subsets = np.array(list(combinations(range(m), d - 1)), dtype=np.int64).reshape(-1, d - 1)
    keep_rows = np.array([[r for r in range(d) if r != k] for k in range(d)], dtype=np.int64)
    signs = (-1.0) ** np.arange(d)
    return subsets, keep_rows, signs


def facet_normals(W: ArrayLike) -> FloatArray:
    """Unit normals of the hyperplanes spanned by each set of d-1 columns of W.

    Rank-deficient subsets (no unique hyperplane) are skipped. For d = 3 the normal is
    the cross product; otherwise the generalised cross product (signed cofactors).

    Args:
        W: Wrench matrix (d, m).

    Returns:
        Normals (p, d), one per independent subset (sign arbitrary).
    """
    W = np.asarray(W, dtype=float)
    d, m = W.shape
    subsets, keep_rows, signs = _subsets(m, d)
    if d == 3:
        a, b = W[:, subsets[:, 0]], W[:, subsets[:, 1]]  # (3, p)
        normals = (a[_ROLL1] * b[_ROLL2] - a[_ROLL2] * b[_ROLL1]).T
    else:
        minors = np.moveaxis(W[:, subsets], 0, 1)[:, keep_rows, :]  # (p, d, d-1, d-1)
        normals = np.linalg.det(minors) * signs
    size = np.sqrt(np.einsum("pi,pi->p", normals, normals))
    col_norms = np.sqrt(np.einsum("ij,ij->j", W, W))
    valid = size > _RANK_RTOL * col_norms[subsets].prod(axis=1)
    if valid.all():
        return normals / size[:, None]
    return normals[valid] / size[valid, None]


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
    the set and minus the Euclidean distance to it elsewhere (bounded least squares).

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
    normals = facet_normals(W)
    spread = np.abs(normals @ W)  # (p, m): |n^T w_k|
    if spread.size == 0 or spread.max() <= _RANK_RTOL * np.abs(W).max():
        gap = _box_distance(W, tmin, tmax, w)
        return -gap if gap > 0 else 0.0
    # Seed eq. (3) as a centred zonotope: hi/lo(n) = n^T W c +/- |n^T W| (t_max - t_min) / 2,
    # c = (t_min + t_max) / 2.
    offset = normals @ (w - W @ (tmin + half))
    return float((spread @ half - np.abs(offset)).min())


def _as_bounds(bound: float | ArrayLike, m: int) -> FloatArray:
    """Tension bounds as an (m,) float array."""
    arr = np.asarray(bound, dtype=float)
    if arr.shape == (m,):
        return arr
    if arr.ndim == 0:
        return np.full(m, float(arr))
    raise ValueError(f"tension bounds have shape {arr.shape}, expected () or ({m},)")


def _box_distance(W: FloatArray, tmin: FloatArray, tmax: FloatArray, w: FloatArray) -> float:
    """Euclidean distance from w to ``{W t : tmin <= t <= tmax}`` (bounded least squares)."""
    fixed = tmax <= tmin
    rhs = w - W[:, fixed] @ tmin[fixed]
    if np.all(fixed):
        return float(np.linalg.norm(rhs))
    sol = lsq_linear(W[:, ~fixed], rhs, bounds=(tmin[~fixed], tmax[~fixed]), tol=1e-12)
    dist = float(np.linalg.norm(W[:, ~fixed] @ sol.x - rhs))
    return dist if dist > _RANK_RTOL * (1.0 + np.linalg.norm(w)) else 0.0
