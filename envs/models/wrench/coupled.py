"""Capacity margin of coupled tension spaces: the support-function method.

When a quadrotor holds two cables, the tension space T is a box cut by ellipses (ACTS
paper, "Coupled Tension ACTS"), and the available wrench set ``A = W(T)`` is convex but
no longer a polytope: hyperplane shifting does not apply. For any convex set

    gamma(w) = min over unit n of ( h_A(n) - n^T w ),   h_A(n) = max_{a in A} n^T a,

is the signed distance of w to the boundary of A: inside, the distance to the boundary
(attained at the normal of the nearest boundary point); outside, minus the Euclidean
distance to A. On a polytope it agrees with hyperplane shifting inside (the minimum is
at a facet normal); outside, hyperplane shifting reports the largest facet violation
instead, which is never larger in magnitude.

How it is computed, and why it is exact where it matters:

1. Outside or not: the distance ``min_{t in T} ||W t - w||`` is a small convex program,
   solved by the compiled barrier method of
   :func:`~multilift.envs.models.wrench.square.set_distance` (by cvxpy only where T has no
   interior); a positive distance is the answer (negated).
2. Inside, ``n -> h_A(n) - n^T w`` is convex, but minimising it over the sphere is not a
   convex problem (it asks for the nearest boundary point from inside). Every unit n
   gives an upper bound, evaluated in closed form with ``h_A(n) = h_T(W^T n)``
   (:meth:`TensionSpace.support`, vectorised). Candidates: the hyperplane-shifting
   normals of every d-1 columns of W (the flat facets, exact for uncoupled systems)
   and a deterministic random sample of the sphere.
3. From the best distinct candidates, a monotone local descent: shoot a ray from w
   along e to the boundary (``max s : w + s e in A``, again a convex SOCP), take the
   boundary normal there (the equality constraint's dual) as the next e. Each step can
   only shorten the ray (the supporting hyperplane bounds the next one), and a fixed
   point is a nearest-boundary (KKT) point.

cvxpy (and its bundled Clarabel solver) is imported only when the descent runs; its
programs are in :mod:`~multilift.envs.models.wrench.socp`. When W
is square and invertible, :mod:`multilift.envs.models.wrench.square` gives the same
margin in closed form, much faster; :func:`~multilift.envs.models.wrench.system_capacity_margin`
uses it there, and the tests check that both methods agree.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from multilift.envs.models.cable_system import FloatArray
from multilift.envs.models.wrench.socp import Programs, bound_programs
from multilift.envs.models.wrench.square import set_distance, space_arrays
from multilift.envs.models.wrench.tension_space import TensionSpace
from multilift.envs.models.wrench.zonotope import facet_normals, weight_moments

_INSIDE_RTOL = 1e-7  # a distance below this (relative to the wrench scale) counts as inside


def wrench_set_distance(W: ArrayLike, space: TensionSpace, w: ArrayLike) -> float:
    """Euclidean distance from w to ``A = W(T)`` (0 inside).

    The compiled barrier method (:func:`~multilift.envs.models.wrench.square.set_distance`);
    cvxpy's SOCP where T has no interior.

    Args:
        W: Wrench matrix (d, m).
        space: Tension space of the m cables.
        w: Wrench (d,), N (and N m).

    Returns:
        The distance (same units as w); inf if T is empty.
    """
    return _set_distance(np.asarray(W, float), space, np.asarray(w, float))[0]


def _set_distance(W: FloatArray, space: TensionSpace, w: FloatArray) -> tuple[float, FloatArray]:
    """Distance from w to A (0 inside; inf if T is empty) and the nearest point of A."""
    if space.is_empty():
        return float("inf"), np.full(len(w), np.nan)
    t = np.empty(space.m)
    dist = float(set_distance(*space_arrays(W, w, space), t))
    if np.isnan(dist):
        return bound_programs(W, space, w).distance()
    return dist, W @ t


def support_gap(
    W: FloatArray, space: TensionSpace, w: FloatArray, normals: FloatArray
) -> FloatArray:
    """``h_A(n) - n^T w`` for unit normals (k, d), in closed form (k,)."""
    h, _ = space.support(normals @ W)
    return h - normals @ w


def _distinct_best(normals: FloatArray, gap: FloatArray, count: int) -> list[FloatArray]:
    """Up to ``count`` lowest-gap normals, pairwise more than about 15 deg apart."""
    chosen: list[FloatArray] = []
    for idx in np.argsort(gap):
        if all(normals[idx] @ c < 0.965 for c in chosen):
            chosen.append(normals[idx])
            if len(chosen) == count:
                break
    return chosen


def _descend(
    programs: Programs,
    W: FloatArray,
    space: TensionSpace,
    w: FloatArray,
    e: FloatArray,
    max_iter: int,
) -> tuple[float, FloatArray]:
    """Ray-normal descent from direction e: the smallest upper bound found, and its direction.

    Both bounds come with a direction n such that ``w + (bound + eps) n`` is outside A:
    a ray's boundary point, or a supporting hyperplane with normal n.
    """
    best, best_dir, previous = float("inf"), e, float("inf")
    for _ in range(max_iter):
        s, normal = programs.ray(e)
        if s < best:
            best, best_dir = s, e
        if normal is None:
            break
        gap = float(support_gap(W, space, w, normal[None, :])[0])
        if gap < best:
            best, best_dir = gap, normal
        if s >= previous - 1e-12 * (1.0 + previous):
            break
        previous, e = s, normal
    return best, best_dir


def support_margin(
    W: ArrayLike,
    space: TensionSpace,
    w: ArrayLike,
    *,
    char_length: float | None = None,
    n_samples: int | None = None,
    n_starts: int = 4,
    max_iter: int = 40,
    seed: int = 0,
) -> float:
    """Capacity margin ``gamma = min_{|n|=1} h_A(n) - n^T w`` of ``A = W(T)`` (any T).

    See the module docstring for the method and its guarantees. On uncoupled systems
    it equals :func:`multilift.envs.models.wrench.capacity_margin` inside the set.

    Args:
        W: Wrench matrix (d, m).
        space: Tension space (coupled or not).
        w: Required wrench (d,), N (and N m).
        char_length: For d = 6, length L (m) dividing moments so that gamma is in N.
        n_samples: Random unit directions tried (default ``200 d^2``).
        n_starts: Local descents, from the best distinct candidates.
        max_iter: Ray steps per descent.
        seed: Seed of the direction sample (the result is deterministic).

    Returns:
        gamma (N): distance to the boundary inside, minus the distance to A outside,
        -inf if T is empty.
    """
    return weakest_direction(
        W,
        space,
        w,
        char_length=char_length,
        n_samples=n_samples,
        n_starts=n_starts,
        max_iter=max_iter,
        seed=seed,
    )[0]


def weakest_direction(
    W: ArrayLike,
    space: TensionSpace,
    w: ArrayLike,
    *,
    char_length: float | None = None,
    n_samples: int | None = None,
    n_starts: int = 4,
    max_iter: int = 40,
    seed: int = 0,
) -> tuple[float, FloatArray]:
    """Capacity margin and the unit direction n in which it is attained.

    ``w + (gamma + eps) n`` leaves A for any eps > 0: n is the direction in which the
    system is weakest (inside: towards the nearest boundary point; outside: away from
    the nearest point of A). Arguments as :func:`support_margin`.

    Returns:
        ``(gamma, n)``: gamma (N) and n (d,) (in the weighted space if ``char_length``
        is given; NaN if T is empty).
    """
    W, w = weight_moments(W, w, char_length)
    if space.is_empty():
        return -np.inf, np.full(len(w), np.nan)
    dist, nearest = _set_distance(W, space, w)
    if dist > _INSIDE_RTOL * (1.0 + np.linalg.norm(w)):
        return -dist, (w - nearest) / dist
    programs = bound_programs(W, space, w)
    d = len(w)
    facets = facet_normals(W)
    sample = np.random.default_rng(seed).standard_normal((n_samples or 200 * d * d, d))
    normals = np.vstack([facets, -facets, sample / np.linalg.norm(sample, axis=1, keepdims=True)])
    gap = support_gap(W, space, w, normals)
    k = int(np.argmin(gap))
    best, best_dir = float(gap[k]), normals[k]
    for start in _distinct_best(normals, gap, n_starts):
        value, direction = _descend(programs, W, space, w, start, max_iter)
        if value < best:
            best, best_dir = value, direction
    return max(best, 0.0), best_dir
