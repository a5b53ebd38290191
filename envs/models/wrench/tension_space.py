"""Thrust space (1) and tension space (2) of a cable system (ACTS seed, "Wrench Analysis").

Pure numpy. A quadrotor i holding cables J_i must produce the thrust (ACTS seed,
quadrotor dynamics ``f_i v_i + m_i g - sum_{j in J_i} t_j u_j = m_i xdd_i``)

    f_i v_i = sum_{j in J_i} t_j u_j - a_i,   a_i = m_i (g - xdd_i)  ("apparent weight", N),

so the thrust bound ``||f_i v_i|| <= f_bar_i`` is a constraint on the tensions alone:

- one cable (uncoupled): ``t^2 - 2 t u^T a_i + |a_i|^2 - f_bar^2 <= 0``, an interval whose
  upper end is the seed's ``t_bar = m_i g^T u + sqrt(f_bar^2 + m_i^2 g^2 (u_z^2 - 1))``;
- two cables (coupled): ``t_j^2 + t_k^2 + 2 t_j t_k u_j^T u_k - 2 a_i^T (t_j u_j + t_k u_k)
  + |a_i|^2 - f_bar^2 <= 0``, the seed's coupled constraint: an ellipse in (t_j, t_k).

With ``t >= t_min`` this gives the convex tension space T. Quadrotors are quasi-static
(the seed's scope) unless an acceleration ``xdd_i`` is given. The lower thrust bound
``f_min`` is not part of T: ``||f_i v_i|| >= f_min`` is not convex, and it is zero in the
shipped configs (it stays available in :func:`thrust_space`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from multilift.envs.models.cable_system import CableSystemModel, FloatArray

_FEAS_RTOL = 1e-9  # feasibility tolerance of candidate points, relative to f_bar^2 or f_bar


def thrust_space(model: CableSystemModel) -> tuple[FloatArray, FloatArray]:
    """Thrust space H (seed eq. (1)): ``f_min <= f_i <= f_bar`` per quadrotor.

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
        ``(t_low, t_bar)`` (k,) each, N: the roots of the seed's uncoupled thrust
        constraint; NaN where the quadrotor cannot even hold itself.
    """
    ua = np.einsum("ij,ij->i", u, apparent_weight)
    disc = ua**2 - np.einsum("ij,ij->i", apparent_weight, apparent_weight) + max_thrust**2
    root = np.sqrt(np.where(disc >= 0, disc, np.nan))
    return ua - root, ua + root


@dataclass(frozen=True)
class TensionSpace:
    """Tension space T of m cables hanging from n quadrotors (seed eq. (2), coupled case).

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

        ``t_high`` is the seed's t_bar; ``t_low = max(t_min, lower thrust root)``. The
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
        forces = np.zeros((*t.shape[:-1], len(self.max_thrust), 3))
        for i in range(len(self.max_thrust)):
            on_i = self.cable_quad == i
            forces[..., i, :] = t[..., on_i] @ self.u[on_i] - self.apparent_weight[i]
        return np.linalg.norm(forces, axis=-1)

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
        :meth:`_pair_support`). It is the closed-form solution of the convex program
        ``max c^T t s.t. t in T`` (the tests check it against cvxpy).

        Args:
            c: Directions (k, m) in tension space.

        Returns:
            ``(h, t_star)``: values (k,) (N times the unit of c; -inf if T is empty) and
            maximisers (k, m), N.
        """
        c = np.atleast_2d(np.asarray(c, float))
        t_star = np.zeros_like(c)
        s = self.singles
        q = self.cable_quad[s]
        lo, hi = thrust_interval(self.u[s], self.apparent_weight[q], self.max_thrust[q])
        lo = np.maximum(self.t_min[s], lo)
        ok = bool(np.all(lo <= hi))
        t_star[:, s] = np.where(c[:, s] >= 0, hi, lo)
        for j, k in self.pairs:
            t_star[:, [j, k]] = self._pair_support(j, k, c[:, [j, k]])
        h = np.einsum("ij,ij->i", c, t_star)
        return np.where(ok & np.all(np.isfinite(t_star), axis=1), h, -np.inf), t_star

    def pair_quadratic(self, j: int, k: int) -> tuple[float, FloatArray, float]:
        """Coefficients of the seed's coupled thrust constraint of cables j, k.

        ``x^T G x - 2 b^T x + c0 <= 0`` with ``x = (t_j, t_k)``, ``G = [[1, cos], [cos, 1]]``.

        Returns:
            ``(cos, b, c0)``: ``u_j^T u_k``, ``b = (u_j^T a_i, u_k^T a_i)`` (N) and
            ``c0 = |a_i|^2 - f_bar_i^2`` (N^2).
        """
        i = self.cable_quad[j]
        a = self.apparent_weight[i]
        b = np.array([self.u[j] @ a, self.u[k] @ a])
        return float(self.u[j] @ self.u[k]), b, float(a @ a - self.max_thrust[i] ** 2)

    def _pair_support(self, j: int, k: int, c: FloatArray) -> FloatArray:
        """Maximiser of ``c^T x`` over one coupled pair's set (k, 2); NaN if empty.

        The set ``{x >= tau, x^T G x - 2 b^T x + c0 <= 0}`` (seed's coupled constraint,
        ``G = [[1, u_j^T u_k], [u_j^T u_k, 1]]``, ``b = [u_j^T a, u_k^T a]``,
        ``c0 = |a|^2 - f_bar^2``) is an ellipse cut by a wedge. A linear function peaks at
        the ellipse's tangent point or at a vertex: the wedge apex, or where an edge
        ``x_j = tau_j`` or ``x_k = tau_k`` meets the ellipse. Feasible candidates only.
        """
        cos, b, c0 = self.pair_quadratic(j, k)
        G = np.array([[1.0, cos], [cos, 1.0]])
        tau = self.t_min[[j, k]]
        fbar = self.max_thrust[self.cable_quad[j]]
        # Candidates that do not depend on c: apex and edge-ellipse intersections.
        fixed = [tau]
        for free in (0, 1):
            fix = 1 - free
            half_p = G[0, 1] * tau[fix] - b[free]
            const = tau[fix] ** 2 - 2.0 * b[fix] * tau[fix] + c0
            disc = half_p**2 - const
            if disc >= 0:
                for root in (-half_p - np.sqrt(disc), -half_p + np.sqrt(disc)):
                    point = tau.copy()
                    point[free] = root
                    fixed.append(point)
        cands = np.broadcast_to(np.array(fixed), (len(c), len(fixed), 2))
        det = 1.0 - cos**2
        if det > 1e-9:  # tangent point of the ellipse in direction c
            Ginv = np.linalg.inv(G)
            x0 = Ginv @ b
            kappa = float(b @ x0) - c0
            gc = c @ Ginv
            quad = np.einsum("ij,ij->i", gc, c)
            scale = np.sqrt(max(kappa, 0.0) / np.where(quad > 0, quad, 1.0))
            tangent = x0 + gc * np.where(quad > 0, scale, 0.0)[:, None]
            cands = np.concatenate([cands, tangent[:, None, :]], axis=1)
        xj, xk = cands[..., 0], cands[..., 1]
        resid = xj * (xj - 2.0 * b[0]) + xk * (xk - 2.0 * b[1]) + 2.0 * cos * xj * xk + c0
        slack = _FEAS_RTOL * fbar
        feasible = (resid <= slack * fbar) & (xj >= tau[0] - slack) & (xk >= tau[1] - slack)
        values = np.where(feasible, xj * c[:, :1] + xk * c[:, 1:], -np.inf)
        best = np.argmax(values, axis=1)
        out = cands[np.arange(len(c)), best]
        return np.where(np.isfinite(values.max(axis=1))[:, None], out, np.nan)
