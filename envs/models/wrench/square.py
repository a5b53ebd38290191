"""Exact, fast capacity margin when W is square and invertible (m = d), coupled or not.

With m = d and W invertible, ``w = W t`` has the single solution ``t0 = W^{-1} w``: w lies
in ``A = W(T)`` iff t0 lies in T, and the boundary of A is the image of the boundary of
T. T is an intersection of convex sets C_c (half-spaces ``t_j >= t_min_j``, the ends of
each single cable's thrust interval, one elliptic cylinder per coupled pair: the seed's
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

Outside A, gamma is minus the Euclidean distance to A (the convex SOCP of
:func:`~multilift.envs.models.wrench.coupled.wrench_set_distance`), as in the
support-function method. Fly-Crane (3 quadrotors, 6 cables, rigid load) is such a system;
this method is exact there and takes well under a millisecond inside A.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from multilift.envs.models.cable_system import FloatArray
from multilift.envs.models.wrench.coupled import wrench_set_distance
from multilift.envs.models.wrench.tension_space import TensionSpace, thrust_interval
from multilift.envs.models.wrench.zonotope import weight_moments

_ANGLES = np.linspace(0.0, 2.0 * np.pi, 90, endpoint=False)
_NEWTON_STEPS = 5
_PARALLEL_TOL = 1e-9  # 1 - (u_j^T u_k)^2 below this: the pair's cables are parallel


def _ellipse_gap(
    x0: FloatArray, center: FloatArray, radii: FloatArray, metric: FloatArray
) -> float:
    """Distance from x0 (inside) to the ellipse ``center + radii @ (cos a, sin a)`` in a metric.

    With ``p(a) = (center - x0) + radii v(a)``, the squared distance ``p^T S p`` is the
    trigonometric polynomial ``c0 + c1 cos a + s1 sin a + c2 cos 2a + s2 sin 2a``: a grid
    brackets its (at most two) minima and Newton steps polish each of them.

    Args:
        x0: Interior point (2,).
        center: Ellipse centre (2,).
        radii: Map from the unit circle to the ellipse (2, 2).
        metric: Symmetric positive-definite metric S (2, 2).

    Returns:
        ``min_a sqrt(p(a)^T S p(a))``.
    """
    offset = center - x0
    quad = radii.T @ metric @ radii
    lin = 2.0 * radii.T @ metric @ offset
    c0 = offset @ metric @ offset + 0.5 * (quad[0, 0] + quad[1, 1])
    return _trig_polynomial_min(c0, lin[0], lin[1], 0.5 * (quad[0, 0] - quad[1, 1]),
                                quad[0, 1])


@nb.njit(cache=True)
def _trig_polynomial_min(c0: float, c1: float, s1: float, c2: float, s2: float) -> float:
    """Square root of the minimum over a of c0 + c1 cos a + s1 sin a + c2 cos 2a + s2 sin 2a.

    A grid of :data:`_ANGLES` brackets the local minima; Newton steps polish each (every
    angle's value is an upper bound, so a step never undershoots the minimum).
    """
    n = _ANGLES.shape[0]
    f = np.empty(n)
    for i in range(n):
        a = _ANGLES[i]
        f[i] = c0 + c1 * np.cos(a) + s1 * np.sin(a) + c2 * np.cos(2 * a) + s2 * np.sin(2 * a)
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


def _pair_gaps(space: TensionSpace, Winv: FloatArray, t0: FloatArray) -> list[float]:
    """Distances from t0 to the complement of each coupled pair's thrust constraint."""
    gaps = []
    for j, k in space.pairs:
        cos, b, c0 = space.pair_quadratic(j, k)
        if 1.0 - cos**2 < _PARALLEL_TOL:  # parallel cables: a slab in t_j + t_k
            i = space.cable_quad[j]
            lo, hi = thrust_interval(
                space.u[[j]], space.apparent_weight[[i]], space.max_thrust[[i]]
            )
            total, size = t0[j] + t0[k], np.linalg.norm(Winv[j] + Winv[k])
            gaps.append(float(min(total - lo[0], hi[0] - total) / size))
            continue
        G = np.array([[1.0, cos], [cos, 1.0]])
        center = np.linalg.solve(G, b)
        kappa = float(b @ center) - c0  # (x - c)^T G (x - c) <= kappa
        chol = np.linalg.cholesky(G)  # G = L L^T; x = c + sqrt(kappa) L^{-T} (cos, sin)
        radii = np.sqrt(kappa) * np.linalg.inv(chol.T)
        rows = Winv[[j, k]]
        gaps.append(_ellipse_gap(t0[[j, k]], center, radii, np.linalg.inv(rows @ rows.T)))
    return gaps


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
        numpy.linalg.LinAlgError: if W is singular.
    """
    W, w = weight_moments(W, w, char_length)
    if W.shape[0] != W.shape[1]:
        raise ValueError(f"square_margin needs a square W, got shape {W.shape}")
    Winv = np.linalg.inv(W)
    t0 = Winv @ w
    if not space.contains(t0, tol=0.0):
        if space.is_empty():
            return -np.inf
        dist = wrench_set_distance(W, space, w)
        return -dist if dist > 0 else 0.0
    row = np.linalg.norm(Winv, axis=1)
    s = space.singles
    q = space.cable_quad[s]
    lo, hi = thrust_interval(space.u[s], space.apparent_weight[q], space.max_thrust[q])
    facets = np.concatenate(
        [(t0 - space.t_min) / row, (t0[s] - lo) / row[s], (hi - t0[s]) / row[s]]
    )
    return float(min([facets.min(), *_pair_gaps(space, Winv, t0)]))
