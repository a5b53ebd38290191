"""Thrust space (1) and tension space (2) of a cable system (ACTS paper, "Wrench Analysis").

Numpy API over numba-compiled cores (the same functions the env's compiled step calls,
through :mod:`~multilift.envs.models.wrench.system`). A quadrotor i holding cables J_i
must produce the thrust (ACTS paper, quadrotor dynamics
``f_i v_i + m_i g - sum_{j in J_i} t_j u_j = m_i xdd_i``)

    f_i v_i = sum_{j in J_i} t_j u_j - a_i,   a_i = m_i (g - xdd_i)  ("apparent weight", N),

so the thrust bound ``||f_i v_i|| <= f_bar_i`` is a constraint on the tensions alone:

- one cable (uncoupled): ``t^2 - 2 t u^T a_i + |a_i|^2 - f_bar^2 <= 0``, an interval whose
  upper end is the paper's ``t_bar = m_i g^T u + sqrt(f_bar^2 + m_i^2 g^2 (u_z^2 - 1))``;
- two cables (coupled): ``t_j^2 + t_k^2 + 2 t_j t_k u_j^T u_k - 2 a_i^T (t_j u_j + t_k u_k)
  + |a_i|^2 - f_bar^2 <= 0``, the paper's coupled constraint: an ellipse in (t_j, t_k).

With ``t >= t_min`` this gives the convex tension space T. Quadrotors are quasi-static
(the paper's scope) unless an acceleration ``xdd_i`` is given. The lower thrust bound
``f_min`` is not part of T: ``||f_i v_i|| >= f_min`` is not convex, and it is zero in the
shipped configs (it stays available in :func:`thrust_space`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from multilift.envs.models import JIT as _JIT
from multilift.envs.models.cable_system import CableSystemModel, FloatArray

_FEAS_RTOL = 1e-9  # feasibility tolerance of candidate points, relative to f_bar^2 or f_bar


@nb.njit(**_JIT)
def interval_roots(ua: float, aa: float, fbar: float) -> tuple[float, float]:
    """Roots of ``t^2 - 2 t ua + aa - fbar^2`` (one cable's thrust constraint); NaN if none."""
    disc = ua * ua - aa + fbar * fbar
    if disc >= 0.0:
        root = np.sqrt(disc)
        return ua - root, ua + root
    return np.nan, np.nan


@nb.njit(**_JIT)
def intervals_into(u: np.ndarray, weight: np.ndarray, fbar: np.ndarray, lo: np.ndarray,
                   hi: np.ndarray) -> None:
    """:func:`thrust_interval` of k cables into ``lo`` and ``hi`` (k,)."""
    for i in range(u.shape[0]):
        ua = u[i, 0] * weight[i, 0] + u[i, 1] * weight[i, 1] + u[i, 2] * weight[i, 2]
        aa = weight[i, 0] ** 2 + weight[i, 1] ** 2 + weight[i, 2] ** 2
        lo[i], hi[i] = interval_roots(ua, aa, fbar[i])


@nb.njit(**_JIT)
def pair_quadratic_of(uj: np.ndarray, uk: np.ndarray, a: np.ndarray,
                      fbar: float) -> tuple[float, float, float, float]:
    """``(cos, b_j, b_k, c0)`` of the coupled constraint (:meth:`TensionSpace.pair_quadratic`)."""
    cos = uj[0] * uk[0] + uj[1] * uk[1] + uj[2] * uk[2]
    bj = uj[0] * a[0] + uj[1] * a[1] + uj[2] * a[2]
    bk = uk[0] * a[0] + uk[1] * a[1] + uk[2] * a[2]
    return cos, bj, bk, a[0] * a[0] + a[1] * a[1] + a[2] * a[2] - fbar * fbar


@nb.njit(**_JIT)
def pair_support_point(cos: float, bj: float, bk: float, c0: float, tau_j: float,
                       tau_k: float, fbar: float, cj: float,
                       ck: float) -> tuple[float, float]:
    """Maximiser of ``cj x_j + ck x_k`` over one coupled pair's set; NaN if it is empty.

    The set ``{x >= tau, x^T G x - 2 b^T x + c0 <= 0}`` (``G = [[1, cos], [cos, 1]]``)
    is an ellipse cut by a wedge; a linear function peaks at the ellipse's tangent point or
    at a vertex: the wedge apex, or where an edge ``x_j = tau_j`` or ``x_k = tau_k`` meets
    the ellipse. Feasible candidates only; ties go to the first in that order.
    """
    slack = _FEAS_RTOL * fbar
    best, best_j, best_k = -np.inf, np.nan, np.nan
    b = (bj, bk)
    tau = (tau_j, tau_k)
    for cand in range(6):
        if cand == 0:
            xj, xk = tau_j, tau_k
        elif cand < 5:  # edge x_fix = tau_fix meets the ellipse (two roots per edge)
            free = (cand - 1) // 2
            fix = 1 - free
            half_p = cos * tau[fix] - b[free]
            disc = half_p * half_p - (tau[fix] * tau[fix] - 2.0 * b[fix] * tau[fix] + c0)
            if disc < 0.0:
                continue
            root = -half_p - np.sqrt(disc) if cand % 2 == 1 else -half_p + np.sqrt(disc)
            xj, xk = (root, tau_k) if free == 0 else (tau_j, root)
        else:  # tangent point of the ellipse in direction c
            det = 1.0 - cos * cos
            if det <= 1e-9:
                continue
            x0j, x0k = (bj - cos * bk) / det, (bk - cos * bj) / det
            kappa = bj * x0j + bk * x0k - c0
            gj, gk = (cj - cos * ck) / det, (ck - cos * cj) / det
            quad = gj * cj + gk * ck
            scale = np.sqrt(max(kappa, 0.0) / quad) if quad > 0.0 else 0.0
            xj, xk = x0j + gj * scale, x0k + gk * scale
        resid = xj * (xj - 2.0 * bj) + xk * (xk - 2.0 * bk) + 2.0 * cos * xj * xk + c0
        if resid <= slack * fbar and xj >= tau_j - slack and xk >= tau_k - slack:
            value = xj * cj + xk * ck
            if value > best or np.isnan(best_j):
                best, best_j, best_k = value, xj, xk
    return best_j, best_k


@nb.njit(**_JIT)
def space_support(c: np.ndarray, u: np.ndarray, cable_quad: np.ndarray,
                  singles: np.ndarray, pairs: np.ndarray, weight: np.ndarray,
                  fbar: np.ndarray, t_min: np.ndarray, h: np.ndarray,
                  t_star: np.ndarray) -> None:
    """:meth:`TensionSpace.support` of directions c (k, m) into h (k,) and t_star (k, m)."""
    ok = True
    lo = np.empty(singles.shape[0])
    hi = np.empty(singles.shape[0])
    for a in range(singles.shape[0]):
        j = singles[a]
        i = cable_quad[j]
        ua = u[j, 0] * weight[i, 0] + u[j, 1] * weight[i, 1] + u[j, 2] * weight[i, 2]
        aa = weight[i, 0] ** 2 + weight[i, 1] ** 2 + weight[i, 2] ** 2
        low, hi[a] = interval_roots(ua, aa, fbar[i])
        lo[a] = max(t_min[j], low) if not np.isnan(low) else np.nan
        ok = ok and lo[a] <= hi[a]
    for r in range(c.shape[0]):
        for a in range(singles.shape[0]):
            j = singles[a]
            t_star[r, j] = hi[a] if c[r, j] >= 0.0 else lo[a]
        for p in range(pairs.shape[0]):
            j, k = pairs[p, 0], pairs[p, 1]
            i = cable_quad[j]
            cos, bj, bk, c0 = pair_quadratic_of(u[j], u[k], weight[i], fbar[i])
            t_star[r, j], t_star[r, k] = pair_support_point(
                cos, bj, bk, c0, t_min[j], t_min[k], fbar[i], c[r, j], c[r, k])
        value, finite = 0.0, ok
        for j in range(c.shape[1]):
            value += c[r, j] * t_star[r, j]
            finite = finite and np.isfinite(t_star[r, j])
        h[r] = value if finite else -np.inf


@nb.njit(**_JIT)
def thrust_norms(t: np.ndarray, u: np.ndarray, cable_quad: np.ndarray, weight: np.ndarray,
                 out: np.ndarray) -> None:
    """``||sum_{j on i} t_j u_j - a_i||`` of tensions t (k, m) into out (k, n), N."""
    n = weight.shape[0]
    f = np.empty((n, 3))
    for r in range(t.shape[0]):
        for i in range(n):
            for c in range(3):
                f[i, c] = 0.0
        for j in range(t.shape[1]):
            i = cable_quad[j]
            for c in range(3):
                f[i, c] += t[r, j] * u[j, c]
        for i in range(n):
            out[r, i] = np.sqrt((f[i, 0] - weight[i, 0]) ** 2 + (f[i, 1] - weight[i, 1]) ** 2
                                + (f[i, 2] - weight[i, 2]) ** 2)


@nb.njit(**_JIT)
def contains_point(t: np.ndarray, u: np.ndarray, cable_quad: np.ndarray, weight: np.ndarray,
                   fbar: np.ndarray, t_min: np.ndarray, tol: float) -> bool:
    """Whether tensions t (m,) lie in T up to ``tol`` (N) (:meth:`TensionSpace.contains`)."""
    for j in range(t.shape[0]):
        if not t[j] >= t_min[j] - tol:
            return False
    norms = np.empty((1, weight.shape[0]))
    thrust_norms(t.reshape((1, t.shape[0])), u, cable_quad, weight, norms)
    for i in range(weight.shape[0]):
        if not norms[0, i] <= fbar[i] + tol:
            return False
    return True


@nb.njit(**_JIT)
def apparent_weights(quad_mass: np.ndarray, gravity: float, quad_acc: np.ndarray,
                     out: np.ndarray) -> None:
    """``a_i = m_i (g - xdd_i)`` (n, 3), N, with ``g = [0, 0, -gravity]`` and xdd_i (n, 3)."""
    for i in range(quad_mass.shape[0]):
        out[i, 0] = quad_mass[i] * (0.0 - quad_acc[i, 0])
        out[i, 1] = quad_mass[i] * (0.0 - quad_acc[i, 1])
        out[i, 2] = quad_mass[i] * (-gravity - quad_acc[i, 2])


def thrust_space(model: CableSystemModel) -> tuple[FloatArray, FloatArray]:
    """Thrust space H (paper eq. (1)): ``f_min <= f_i <= f_bar`` per quadrotor.

    Returns:
        ``(f_min, f_max)``, each (n,), N.
    """
    return model.min_thrust.copy(), model.max_thrust.copy()


def thrust_magnitudes(
    model: CableSystemModel,
    tensions: ArrayLike,
    u: ArrayLike,
    quad_acc: ArrayLike | None = None,
) -> FloatArray:
    """Thrust each quadrotor needs for given cable tensions, ``||f_i v_i||`` (n,), N."""
    f = model.thrust_vectors(np.asarray(tensions, float), np.asarray(u, float), quad_acc)
    return np.linalg.norm(f, axis=1)


def thrust_interval(
    u: FloatArray, apparent_weight: FloatArray, max_thrust: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Tensions one cable can take from its quadrotor, ``||t u - a|| <= f_bar``.

    Args:
        u: Cable unit vectors (k, 3).
        apparent_weight: ``a = m_i (g - xdd_i)`` of each cable's quadrotor (k, 3), N.
        max_thrust: ``f_bar`` of each cable's quadrotor (k,), N.

    Returns:
        ``(t_low, t_bar)`` (k,) each, N: the roots of the paper's uncoupled thrust
        constraint; NaN where the quadrotor cannot even hold itself.
    """
    u = np.ascontiguousarray(u, dtype=float).reshape(-1, 3)
    weight = np.ascontiguousarray(np.broadcast_to(apparent_weight, u.shape), dtype=float)
    fbar = np.ascontiguousarray(np.broadcast_to(max_thrust, u.shape[:1]), dtype=float)
    lo, hi = np.empty(len(u)), np.empty(len(u))
    intervals_into(u, weight, fbar, lo, hi)
    return lo, hi


@dataclass(frozen=True)
class TensionSpace:
    """Tension space T of m cables hanging from n quadrotors (paper eq. (2), coupled case).

    ``T = {t : t >= t_min, ||sum_{j on i} t_j u_j - a_i|| <= f_bar_i for every i}``, a
    convex set: a box when every quadrotor holds one cable, with an elliptic face per
    quadrotor holding two.

    Attributes:
        u: Cable unit vectors, anchor to quadrotor (m, 3).
        cable_quad: Quadrotor of each cable (m,).
        apparent_weight: ``a_i = m_i (g - xdd_i)`` per quadrotor (n, 3), N.
        max_thrust: ``f_bar_i`` per quadrotor (n,), N.
        t_min: Lower tension bound per cable (m,), N.
        singles: Cables alone on their quadrotor (derived).
        pairs: Cable pairs (j, k) sharing a quadrotor, shape (p, 2) (derived).
    """

    u: FloatArray
    cable_quad: NDArray[np.int64]
    apparent_weight: FloatArray
    max_thrust: FloatArray
    t_min: FloatArray
    singles: NDArray[np.int64] = field(init=False, repr=False)
    pairs: NDArray[np.int64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        counts = np.bincount(self.cable_quad, minlength=len(self.max_thrust))
        if counts.max() > 2:
            raise ValueError(f"a quadrotor holds at most 2 cables, got counts {counts}")
        if counts.max() == 1:
            singles, pairs = np.arange(len(self.cable_quad)), np.zeros((0, 2), dtype=np.int64)
        else:
            singles = np.flatnonzero(counts[self.cable_quad] == 1)
            doubled = [np.flatnonzero(self.cable_quad == i) for i in np.flatnonzero(counts == 2)]
            pairs = np.array(doubled, dtype=np.int64)
        object.__setattr__(self, "singles", singles)
        object.__setattr__(self, "pairs", pairs)

    @classmethod
    def from_model(
        cls,
        model: CableSystemModel,
        u: ArrayLike,
        t_min: float | ArrayLike = 0.0,
        quad_acc: ArrayLike | None = None,
    ) -> TensionSpace:
        """Tension space of ``model`` with cable directions ``u`` (m, 3).

        Args:
            model: The cable system.
            u: Unit cable vectors, anchor to quadrotor (m, 3).
            t_min: Lower tension bound (scalar or (m,)), N.
            quad_acc: Quadrotor accelerations xdd_i (n, 3) or (3,), m/s^2; None for
                quasi-static quadrotors.
        """
        acc = np.zeros((model.n, 3)) if quad_acc is None else np.asarray(quad_acc, float)
        weight = model.quad_mass[:, None] * (model.g_vec - np.broadcast_to(acc, (model.n, 3)))
        return cls(
            u=np.asarray(u, float),
            cable_quad=model.cable_quad,
            apparent_weight=weight,
            max_thrust=model.max_thrust.astype(float),
            t_min=np.broadcast_to(np.asarray(t_min, float), (model.m,)).copy(),
        )

    @property
    def m(self) -> int:
        """Number of cables."""
        return len(self.cable_quad)

    @property
    def coupled(self) -> bool:
        """True when some quadrotor holds two cables."""
        return len(self.pairs) > 0

    def box(self) -> tuple[FloatArray, FloatArray]:
        """Per-cable bounds ``(t_low, t_high)`` (m,), N, of an uncoupled tension space.

        ``t_high`` is the paper's t_bar; ``t_low = max(t_min, lower thrust root)``. The
        box is empty (``t_low > t_high`` or NaN) where a quadrotor cannot hold itself.

        Raises:
            ValueError: if the space is coupled (it is not a box).
        """
        if self.coupled:
            raise ValueError("a coupled tension space is not a box")
        q = self.cable_quad
        lo, hi = thrust_interval(self.u, self.apparent_weight[q], self.max_thrust[q])
        return np.maximum(self.t_min, lo), hi

    def thrusts(self, t: ArrayLike) -> FloatArray:
        """Thrust magnitudes ``||sum_j t_j u_j - a_i||`` needed for tensions t (..., n), N."""
        t = np.asarray(t, float)
        flat = np.ascontiguousarray(t.reshape(-1, t.shape[-1]))
        out = np.empty((len(flat), len(self.max_thrust)))
        thrust_norms(flat, np.ascontiguousarray(self.u), self.cable_quad,
                     np.ascontiguousarray(self.apparent_weight), out)
        return out.reshape(*t.shape[:-1], len(self.max_thrust))

    def contains(self, t: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
        """Whether tensions t (..., m) lie in T, up to ``tol`` (N)."""
        t = np.asarray(t, float)
        above = np.all(t >= self.t_min - tol, axis=-1)
        return above & np.all(self.thrusts(t) <= self.max_thrust + tol, axis=-1)

    def is_empty(self) -> bool:
        """True when no tension satisfies every constraint (T is empty)."""
        if not self.coupled:
            lo, hi = self.box()
            return not bool(np.all(lo <= hi))
        return not np.isfinite(self.support(np.ones((1, self.m)))[0][0])

    def support(self, c: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Support function ``h_T(c) = max_{t in T} c^T t`` and a maximiser, per direction.

        Exact and vectorised: T is a product over quadrotors, so the maximum splits into
        one interval per single cable and one planar convex set per coupled pair, whose
        maximum lies at the ellipse's tangent point or at a vertex (see
        :func:`pair_support_point`). It is the closed-form solution of the convex program
        ``max c^T t s.t. t in T`` (the tests check it against cvxpy).

        Args:
            c: Directions (k, m) in tension space.

        Returns:
            ``(h, t_star)``: values (k,) (N times the unit of c; -inf if T is empty) and
            maximisers (k, m), N.
        """
        c = np.ascontiguousarray(np.atleast_2d(np.asarray(c, float)))
        h, t_star = np.empty(len(c)), np.zeros_like(c)
        space_support(c, self.u, self.cable_quad, self.singles, self.pairs,
                      self.apparent_weight, self.max_thrust, self.t_min, h, t_star)
        return h, t_star

    def pair_quadratic(self, j: int, k: int) -> tuple[float, FloatArray, float]:
        """Coefficients of the paper's coupled thrust constraint of cables j, k.

        ``x^T G x - 2 b^T x + c0 <= 0`` with ``x = (t_j, t_k)``, ``G = [[1, cos], [cos, 1]]``.

        Returns:
            ``(cos, b, c0)``: ``u_j^T u_k``, ``b = (u_j^T a_i, u_k^T a_i)`` (N) and
            ``c0 = |a_i|^2 - f_bar_i^2`` (N^2).
        """
        i = self.cable_quad[j]
        cos, bj, bk, c0 = pair_quadratic_of(self.u[j], self.u[k], self.apparent_weight[i],
                                            float(self.max_thrust[i]))
        return cos, np.array([bj, bk]), c0
