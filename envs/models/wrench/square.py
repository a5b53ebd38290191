"""Exact, fast capacity margin when W is square and invertible (m = d), coupled or not.

With m = d and W invertible, ``w = W t`` has the single solution ``t0 = W^{-1} w``: w lies
in ``A = W(T)`` iff t0 lies in T, and the boundary of A is the image of the boundary of
T. T is an intersection of convex sets C_c (half-spaces ``t_j >= t_min_j``, the ends of
each single cable's thrust interval, one elliptic cylinder per coupled pair: the paper's
coupled thrust constraint), and the complement of T is the union of their complements,
so for t0 inside T

    gamma = min_{t on the boundary of T} ||W (t - t0)|| = min_c dist_W(t0, not C_c),

each term in closed form:

- a half-space ``t_j >= tau`` (or ``<=``): ``|t0_j - tau| / ||e_j^T W^{-1}||``, which is
  hyperplane shifting's facet distance;
- an elliptic cylinder over ``(t_j, t_k)``: the other tensions are free, which leaves the
  2-D distance from ``(t0_j, t0_k)`` to the ellipse in the metric
  ``S = (P P^T)^{-1}``, P the rows j, k of ``W^{-1}``; it is minimised over the ellipse's
  angle by a grid and Newton steps from every local minimum (every angle gives an
  upper bound, so a step can never undershoot).

Outside A, gamma is minus the Euclidean distance to A, as in the support-function
method: ``min_{t in T} ||W t - w||``, a small convex program solved here by a log-barrier
Newton method (:func:`set_distance`, also behind
:func:`~multilift.envs.models.wrench.coupled.wrench_set_distance`). Fly-Crane (3 quadrotors,
6 cables, rigid load) is such a system; this method is exact there.

Everything is compiled with numba (:func:`square_margin_core`); the numpy API
(:func:`square_margin`) and the env's compiled step call the same functions.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from multilift.envs.models import JIT as _JIT
from multilift.envs.models.wrench.socp import cvxpy_set_distance
from multilift.envs.models.wrench.tension_space import (
    TensionSpace,
    contains_point,
    interval_roots,
    pair_quadratic_of,
    pair_support_point,
)
from multilift.envs.models.wrench.zonotope import weight_moments

_ANGLES = np.linspace(0.0, 2.0 * np.pi, 90, endpoint=False)
_GRID = np.stack([np.cos(_ANGLES), np.sin(_ANGLES), np.cos(2 * _ANGLES), np.sin(2 * _ANGLES)])
_NEWTON_STEPS = 5
_PARALLEL_TOL = 1e-9  # 1 - (u_j^T u_k)^2 below this: the pair's cables are parallel
_MAX_CONDITION = 1e10  # ||W||_F ||W^-1||_F beyond this: W counts as singular
#: Status of :func:`square_margin_core`: gamma computed; W singular; the barrier method
#: found no strictly feasible start (T has no interior).
OK, SINGULAR, NO_INTERIOR = 0, 1, 2


@nb.njit(**_JIT)
def _trig_polynomial_min(c0: float, c1: float, s1: float, c2: float, s2: float) -> float:
    """Square root of the minimum over a of c0 + c1 cos a + s1 sin a + c2 cos 2a + s2 sin 2a.

    A grid of :data:`_ANGLES` brackets the local minima; Newton steps polish each (every
    angle's value is an upper bound, so a step never undershoots the minimum).
    """
    n = _ANGLES.shape[0]
    f = np.empty(n)
    for i in range(n):
        f[i] = c0 + c1 * _GRID[0, i] + s1 * _GRID[1, i] + c2 * _GRID[2, i] + s2 * _GRID[3, i]
    best = f.min()
    for i in range(n):
        if f[i] <= f[i - 1] and f[i] <= f[(i + 1) % n]:
            a = _ANGLES[i]
            for _ in range(_NEWTON_STEPS):
                cos, sin, cos2, sin2 = np.cos(a), np.sin(a), np.cos(2 * a), np.sin(2 * a)
                slope = -c1 * sin + s1 * cos - 2 * c2 * sin2 + 2 * s2 * cos2
                curve = -c1 * cos - s1 * sin - 4 * c2 * cos2 - 4 * s2 * sin2
                if curve > 0:
                    a -= slope / curve
            value = c0 + c1 * np.cos(a) + s1 * np.sin(a) + c2 * np.cos(2 * a) + s2 * np.sin(2 * a)
            best = min(best, value)
    return np.sqrt(max(best, 0.0))


@nb.njit(**_JIT)
def invert(a: np.ndarray, out: np.ndarray) -> bool:
    """Inverse of a small square matrix into ``out`` (Gauss-Jordan, partial pivoting).

    Returns False (``out`` undefined) when a pivot vanishes.
    """
    n = a.shape[0]
    lu = a.copy()
    for r in range(n):
        for c in range(n):
            out[r, c] = 1.0 if r == c else 0.0
    for c in range(n):
        piv = c
        for r in range(c + 1, n):
            if abs(lu[r, c]) > abs(lu[piv, c]):
                piv = r
        if lu[piv, c] == 0.0:
            return False
        for k in range(n):
            lu[c, k], lu[piv, k] = lu[piv, k], lu[c, k]
            out[c, k], out[piv, k] = out[piv, k], out[c, k]
        inv = 1.0 / lu[c, c]
        for k in range(n):
            lu[c, k] *= inv
            out[c, k] *= inv
        for r in range(n):
            if r != c and lu[r, c] != 0.0:
                f = lu[r, c]
                for k in range(n):
                    lu[r, k] -= f * lu[c, k]
                    out[r, k] -= f * out[c, k]
    return True


@nb.njit(**_JIT)
def _ellipse_gap(x0j: float, x0k: float, cos: float, bj: float, bk: float, c0: float,
                 pj: np.ndarray, pk: np.ndarray) -> float:
    """Distance from (x0j, x0k) inside to one coupled pair's ellipse, in the pair's metric.

    The ellipse ``x^T G x - 2 b^T x + c0 = 0`` (``G = [[1, cos], [cos, 1]] = L L^T``) is
    ``center + radii (cos a, sin a)`` with ``radii = sqrt(kappa) L^{-T}``; the metric is
    ``S = (P P^T)^{-1}``, P the rows j, k of ``W^{-1}`` (``pj``, ``pk``). With
    ``p(a) = (center - x0) + radii v(a)``, the squared distance ``p^T S p`` is the
    trigonometric polynomial ``c0 + c1 cos a + s1 sin a + c2 cos 2a + s2 sin 2a``.
    """
    det = 1.0 - cos * cos
    cj, ck = (bj - cos * bk) / det, (bk - cos * bj) / det
    kappa = bj * cj + bk * ck - c0
    sq = np.sqrt(det)
    root = np.sqrt(kappa)
    # radii = sqrt(kappa) [[1, -cos / s], [0, 1 / s]], s = sqrt(1 - cos^2)
    r00, r01, r10, r11 = root, -root * cos / sq, 0.0, root / sq
    g00, g01, g11 = np.sum(pj * pj), np.sum(pj * pk), np.sum(pk * pk)
    gd = g00 * g11 - g01 * g01
    s00, s01, s11 = g11 / gd, -g01 / gd, g00 / gd
    oj, ok = cj - x0j, ck - x0k
    # quad = R^T S R, lin = 2 R^T S offset
    sr00, sr01 = s00 * r00 + s01 * r10, s00 * r01 + s01 * r11
    sr10, sr11 = s01 * r00 + s11 * r10, s01 * r01 + s11 * r11
    q00 = r00 * sr00 + r10 * sr10
    q01 = r00 * sr01 + r10 * sr11
    q11 = r01 * sr01 + r11 * sr11
    so_j, so_k = s00 * oj + s01 * ok, s01 * oj + s11 * ok
    lin0, lin1 = 2.0 * (r00 * so_j + r10 * so_k), 2.0 * (r01 * so_j + r11 * so_k)
    const = oj * so_j + ok * so_k + 0.5 * (q00 + q11)
    return _trig_polynomial_min(const, lin0, lin1, 0.5 * (q00 - q11), q01)


@nb.njit(**_JIT)
def _interior_point(u: np.ndarray, cable_quad: np.ndarray, singles: np.ndarray,
                    pairs: np.ndarray, weight: np.ndarray, fbar: np.ndarray,
                    t_min: np.ndarray, t: np.ndarray) -> bool:
    """A strictly feasible point of T into t; False if T is empty or has no interior.

    Per cable alone: the middle of its interval; per coupled pair: the centroid of the
    set's support points in the four axis directions.
    """
    for a in range(singles.shape[0]):
        j = singles[a]
        i = cable_quad[j]
        ua = u[j, 0] * weight[i, 0] + u[j, 1] * weight[i, 1] + u[j, 2] * weight[i, 2]
        aa = weight[i, 0] ** 2 + weight[i, 1] ** 2 + weight[i, 2] ** 2
        lo, hi = interval_roots(ua, aa, fbar[i])
        lo = max(lo, t_min[j])
        if not lo < hi:
            return False
        t[j] = 0.5 * (lo + hi)
    for p in range(pairs.shape[0]):
        j, k = pairs[p, 0], pairs[p, 1]
        i = cable_quad[j]
        cos, bj, bk, c0 = pair_quadratic_of(u[j], u[k], weight[i], fbar[i])
        sj, sk = 0.0, 0.0
        for cj, ck in ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)):
            xj, xk = pair_support_point(cos, bj, bk, c0, t_min[j], t_min[k], fbar[i], cj, ck)
            if np.isnan(xj):
                return False
            sj += 0.25 * xj
            sk += 0.25 * xk
        t[j], t[k] = sj, sk
    return True


@nb.njit(**_JIT)
def _barrier(W: np.ndarray, w: np.ndarray, u: np.ndarray, cable_quad: np.ndarray,
             weight: np.ndarray, fbar: np.ndarray, t_min: np.ndarray, t: np.ndarray,
             mu: float, grad: np.ndarray, hess: np.ndarray) -> float:
    """``0.5 ||W t - w||^2 - mu sum log(slacks)`` at t (inf outside T).

    With its gradient and Hessian into ``grad`` and ``hess`` when ``grad.shape[0] > 0``.
    """
    d, m = W.shape
    want = grad.shape[0] > 0
    res = np.empty(d)
    for r in range(d):
        res[r] = np.sum(W[r] * t) - w[r]
    value = 0.5 * np.sum(res * res)
    if want:
        for j in range(m):
            grad[j] = np.sum(W[:, j] * res)
            for k in range(m):
                hess[j, k] = np.sum(W[:, j] * W[:, k])
    for j in range(m):
        s = t[j] - t_min[j]
        if not s > 0.0:
            return np.inf
        value -= mu * np.log(s)
        if want:
            grad[j] -= mu / s
            hess[j, j] += mu / (s * s)
    return value + _thrust_barrier(u, cable_quad, weight, fbar, t, mu, want, grad, hess)


@nb.njit(**_JIT)
def _thrust_barrier(u: np.ndarray, cable_quad: np.ndarray, weight: np.ndarray,
                    fbar: np.ndarray, t: np.ndarray, mu: float, want: bool, grad: np.ndarray,
                    hess: np.ndarray) -> float:
    """``-mu sum_i log(f_bar_i^2 - ||sum_{j on i} t_j u_j - a_i||^2)`` (inf outside).

    Adds its gradient and Hessian into ``grad`` and ``hess`` when ``want``.
    """
    m, n = t.shape[0], weight.shape[0]
    f = np.zeros((n, 3))
    for j in range(m):
        f[cable_quad[j]] += t[j] * u[j]
    value = 0.0
    for i in range(n):
        e = f[i] - weight[i]
        s = fbar[i] * fbar[i] - np.sum(e * e)  # -q_i
        if not s > 0.0:
            return np.inf
        value -= mu * np.log(s)
        if not want:
            continue
        for j in range(m):
            if cable_quad[j] != i:
                continue
            gj = 2.0 * np.sum(u[j] * e)  # d q_i / d t_j
            grad[j] += mu * gj / s
            for k in range(m):
                if cable_quad[k] == i:
                    gk = 2.0 * np.sum(u[k] * e)
                    hess[j, k] += mu * (gj * gk / (s * s) + 2.0 * np.sum(u[j] * u[k]) / s)
    return value


@nb.njit(**_JIT)
def set_distance(W: np.ndarray, w: np.ndarray, u: np.ndarray, cable_quad: np.ndarray,
                 singles: np.ndarray, pairs: np.ndarray, weight: np.ndarray,
                 fbar: np.ndarray, t_min: np.ndarray, t: np.ndarray) -> float:
    """Euclidean distance ``min_{t in T} ||W t - w||`` from w to ``A = W(T)`` (any W (d, m)).

    A log-barrier Newton method on ``0.5 ||W t - w||^2`` with the constraints of T
    (``t >= t_min``, one convex thrust quadratic per quadrotor), from a strictly feasible
    point, the barrier weight divided by 5 per round until its duality gap bound is below
    1e-14 of the wrench scale squared. The minimiser is left in t (m,). Returns inf if T
    is empty, NaN if T has no interior (no strictly feasible start).
    """
    d, m = W.shape
    n = weight.shape[0]
    if not _interior_point(u, cable_quad, singles, pairs, weight, fbar, t_min, t):
        if space_is_empty(u, cable_quad, singles, pairs, weight, fbar, t_min):
            return np.inf
        return np.nan
    scale2 = 1.0 + np.sum(w * w)
    res = np.empty(d)
    for r in range(d):
        res[r] = np.sum(W[r] * t) - w[r]
    mu = (0.5 * np.sum(res * res) + 1e-3 * scale2) / (m + n)
    grad, hess = np.empty(m), np.empty((m, m))
    none, none2 = np.empty(0), np.empty((0, 0))
    hinv = np.empty((m, m))
    step = np.empty(m)
    trial = np.empty(m)
    while True:
        for _ in range(100):  # Newton on the barrier problem of this mu
            value = _barrier(W, w, u, cable_quad, weight, fbar, t_min, t, mu, grad, hess)
            if not invert(hess, hinv):
                break
            decrement = 0.0
            for j in range(m):
                step[j] = -np.sum(hinv[j] * grad)
                decrement -= grad[j] * step[j]
            if decrement < 1e-20 * scale2:
                break
            alpha = 1.0
            while alpha > 1e-16:
                trial[:] = t + alpha * step
                new = _barrier(W, w, u, cable_quad, weight, fbar, t_min, trial, mu, none,
                               none2)
                if new <= value - 0.25 * alpha * decrement:
                    break
                alpha *= 0.5
            if alpha <= 1e-16:
                break
            t[:] = trial
            if decrement < 1e-14 * scale2:
                break
        if mu * (m + n) < 1e-14 * scale2:
            break
        mu *= 0.2
    for r in range(d):
        res[r] = np.sum(W[r] * t) - w[r]
    return np.sqrt(np.sum(res * res))


@nb.njit(**_JIT)
def space_is_empty(u: np.ndarray, cable_quad: np.ndarray, singles: np.ndarray,
                   pairs: np.ndarray, weight: np.ndarray, fbar: np.ndarray,
                   t_min: np.ndarray) -> bool:
    """True when no tension satisfies every constraint (:meth:`TensionSpace.is_empty`)."""
    for a in range(singles.shape[0]):
        j = singles[a]
        i = cable_quad[j]
        ua = u[j, 0] * weight[i, 0] + u[j, 1] * weight[i, 1] + u[j, 2] * weight[i, 2]
        aa = weight[i, 0] ** 2 + weight[i, 1] ** 2 + weight[i, 2] ** 2
        lo, hi = interval_roots(ua, aa, fbar[i])
        if not max(lo, t_min[j]) <= hi:
            return True
    for p in range(pairs.shape[0]):
        j, k = pairs[p, 0], pairs[p, 1]
        i = cable_quad[j]
        cos, bj, bk, c0 = pair_quadratic_of(u[j], u[k], weight[i], fbar[i])
        xj, _ = pair_support_point(cos, bj, bk, c0, t_min[j], t_min[k], fbar[i], 1.0, 1.0)
        if np.isnan(xj):
            return True
    return False


@nb.njit(**_JIT)
def square_margin_core(W: np.ndarray, w: np.ndarray, u: np.ndarray, cable_quad: np.ndarray,
                       singles: np.ndarray, pairs: np.ndarray, weight: np.ndarray,
                       fbar: np.ndarray, t_min: np.ndarray) -> tuple[float, int]:
    """``(gamma, status)`` of an invertible square W (see the module docstring).

    Status :data:`OK`, :data:`SINGULAR` (``||W||_F ||W^-1||_F`` above 1e10; gamma NaN) or
    :data:`NO_INTERIOR` (outside A and T has no interior; gamma NaN).
    """
    d = W.shape[0]
    Winv = np.empty((d, d))
    if not invert(W, Winv) or np.sqrt(np.sum(W * W) * np.sum(Winv * Winv)) > _MAX_CONDITION:
        return np.nan, SINGULAR
    t0 = np.empty(d)
    for r in range(d):
        t0[r] = np.sum(Winv[r] * w)
    if not contains_point(t0, u, cable_quad, weight, fbar, t_min, 0.0):
        dist = set_distance(W, w, u, cable_quad, singles, pairs, weight, fbar, t_min,
                            np.empty(d))
        if np.isnan(dist):
            return np.nan, NO_INTERIOR
        return (-dist if dist > 0 else 0.0), OK
    row = np.empty(d)
    for r in range(d):
        row[r] = np.sqrt(np.sum(Winv[r] * Winv[r]))
    gamma = np.inf
    for j in range(d):  # t_j >= t_min_j
        gamma = min(gamma, (t0[j] - t_min[j]) / row[j])
    for a in range(singles.shape[0]):  # the ends of a single cable's thrust interval
        j = singles[a]
        i = cable_quad[j]
        ua = u[j, 0] * weight[i, 0] + u[j, 1] * weight[i, 1] + u[j, 2] * weight[i, 2]
        aa = weight[i, 0] ** 2 + weight[i, 1] ** 2 + weight[i, 2] ** 2
        lo, hi = interval_roots(ua, aa, fbar[i])
        gamma = min(gamma, (t0[j] - lo) / row[j], (hi - t0[j]) / row[j])
    for p in range(pairs.shape[0]):  # one elliptic cylinder per coupled pair
        j, k = pairs[p, 0], pairs[p, 1]
        i = cable_quad[j]
        cos, bj, bk, c0 = pair_quadratic_of(u[j], u[k], weight[i], fbar[i])
        if 1.0 - cos * cos < _PARALLEL_TOL:  # parallel cables: a slab in t_j + t_k
            lo, hi = interval_roots(bj, np.sum(weight[i] * weight[i]), fbar[i])
            total = t0[j] + t0[k]
            size = np.sqrt(np.sum((Winv[j] + Winv[k]) ** 2))
            gamma = min(gamma, min(total - lo, hi - total) / size)
        else:
            gamma = min(gamma, _ellipse_gap(t0[j], t0[k], cos, bj, bk, c0, Winv[j], Winv[k]))
    return gamma, OK


def square_margin(
    W: ArrayLike, space: TensionSpace, w: ArrayLike, *, char_length: float | None = None
) -> float:
    """Capacity margin of ``A = W(T)`` for an invertible square W (see the module docstring).

    Args:
        W: Invertible wrench matrix (d, d).
        space: Tension space of the d cables (coupled or not).
        w: Required wrench (d,), N (and N m).
        char_length: For d = 6, length L (m) dividing moments so that gamma is in N.

    Returns:
        gamma (N): distance to the boundary inside, minus the distance to A outside,
        -inf if T is empty.

    Raises:
        ValueError: if W is not square.
        numpy.linalg.LinAlgError: if W is singular (``||W||_F ||W^-1||_F > 1e10``).
    """
    W, w = weight_moments(W, w, char_length)
    if W.shape[0] != W.shape[1]:
        raise ValueError(f"square_margin needs a square W, got shape {W.shape}")
    gamma, status = square_margin_core(*space_arrays(W, w, space))
    if status == SINGULAR:
        raise np.linalg.LinAlgError("square_margin: W is singular")
    if status == NO_INTERIOR:
        dist = cvxpy_set_distance(W, space, w)
        return -dist if dist > 0 else 0.0
    return float(gamma)


def space_arrays(W: ArrayLike, w: ArrayLike, space: TensionSpace) -> tuple[
        np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
        np.ndarray, np.ndarray]:
    """The compiled cores' arguments of a wrench matrix, a wrench and a tension space.

    ``(W, w, u, cable_quad, singles, pairs, a, f_bar, t_min)``, C-contiguous.
    """
    c = np.ascontiguousarray
    return (c(W, dtype=float), c(w, dtype=float), c(space.u, dtype=float),
            c(space.cable_quad, dtype=np.int64), c(space.singles, dtype=np.int64),
            c(space.pairs, dtype=np.int64).reshape(-1, 2), c(space.apparent_weight, dtype=float),
            c(space.max_thrust, dtype=float), c(space.t_min, dtype=float))
