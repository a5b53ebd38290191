"""cvxpy's programs over a tension space: distance to ``A = W(T)`` and ray to its boundary.

The second-order cone programs behind the coupled-tension margins, for where the compiled
barrier method of :func:`~multilift.envs.models.wrench.square.set_distance` does not apply
(T without interior) and for the support-function method's descent
(:mod:`~multilift.envs.models.wrench.coupled`). T is ``t >= t_min`` and one thrust cone
``||U_i t_i - a_i|| <= f_bar_i`` per quadrotor (ACTS paper, eq. (2)).

cvxpy (and its bundled Clarabel solver) is imported only when a program is built; the
programs are compiled once per cable topology and re-solved with new parameters.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from multilift.envs.models.cable_system import FloatArray
from multilift.envs.models.wrench.tension_space import TensionSpace

_SOLVER = "CLARABEL"


def cvxpy_set_distance(W: ArrayLike, space: TensionSpace, w: ArrayLike) -> float:
    """Euclidean distance from w to ``A = W(T)`` by cvxpy's SOCP (any T, also without interior).

    Args:
        W: Wrench matrix (d, m).
        space: Tension space of the m cables.
        w: Wrench (d,), N (and N m).

    Returns:
        The distance (same units as w, 0 inside); inf if T is empty.
    """
    if space.is_empty():
        return float("inf")
    return bound_programs(np.asarray(W, float), space, np.asarray(w, float)).distance()[0]


def _solved(expr: Any) -> FloatArray:
    """The value of a cvxpy variable or parameter after a solve, as a float array."""
    if expr.value is None:
        raise RuntimeError(f"cvxpy {expr.name()} has no value: its program was not solved")
    return np.asarray(expr.value, dtype=float)


class Programs:
    """Distance-to-A and ray-to-boundary SOCPs of one cable topology, compiled once.

    W, w, the ray direction, cable directions, apparent weights, thrust limits and
    t_min are cvxpy parameters (DPP), so a new state only re-solves. Not thread-safe.
    """

    def __init__(self, cable_quad: tuple[int, ...], n: int, d: int) -> None:
        import cvxpy as cp

        m = len(cable_quad)
        self._groups = [np.flatnonzero(np.asarray(cable_quad) == i) for i in range(n)]
        self._W, self._w, self._e = cp.Parameter((d, m)), cp.Parameter(d), cp.Parameter(d)
        self._t_min = cp.Parameter(m)
        self._u = [cp.Parameter((3, len(g))) for g in self._groups]
        self._a = [cp.Parameter(3) for _ in self._groups]
        self._fbar = [cp.Parameter(nonneg=True) for _ in self._groups]
        self._t_dist, t_ray, self._s = cp.Variable(m), cp.Variable(m), cp.Variable()
        self._dist = cp.Problem(
            cp.Minimize(cp.norm(self._W @ self._t_dist - self._w)),
            self._tension_constraints(self._t_dist),
        )
        self._hit = self._W @ t_ray == self._w + self._s * self._e
        self._ray = cp.Problem(cp.Maximize(self._s), [*self._tension_constraints(t_ray), self._hit])

    def _tension_constraints(self, t: Any) -> list[Any]:
        """T: ``t >= t_min`` and one thrust cone ``||U_i t_i - a_i|| <= f_bar_i`` per quadrotor."""
        import cvxpy as cp

        cons = [t >= self._t_min]
        for group, u, a, fbar in zip(self._groups, self._u, self._a, self._fbar, strict=True):
            cons.append(cp.norm(u @ t[group] - a) <= fbar)
        return cons

    def bind(self, W: FloatArray, space: TensionSpace, w: FloatArray) -> Programs:
        """Set the parameters to one (W, T, w)."""
        self._W.value, self._w.value, self._t_min.value = W, w, space.t_min
        for i, group in enumerate(self._groups):
            self._u[i].value = space.u[group].T
            self._a[i].value = space.apparent_weight[i]
            self._fbar[i].value = space.max_thrust[i]
        return self

    def distance(self) -> tuple[float, FloatArray]:
        """Distance from w to A (0 inside) and the nearest point of A."""
        self._dist.solve(solver=_SOLVER)
        return max(float(self._dist.value), 0.0), _solved(self._W) @ _solved(self._t_dist)

    def ray(self, e: FloatArray) -> tuple[float, FloatArray | None]:
        """Distance along unit e from w to the boundary, and the unit normal there."""
        import cvxpy as cp

        self._e.value = e
        try:
            self._ray.solve(solver=_SOLVER)
        except cp.SolverError:
            return float("inf"), None
        if self._ray.status != cp.OPTIMAL or self._hit.dual_value is None:
            return float("inf"), None
        normal = np.asarray(self._hit.dual_value, dtype=float)
        size = float(np.linalg.norm(normal))
        if size == 0.0:
            return float(_solved(self._s)), None
        return float(_solved(self._s)), normal * np.sign(normal @ e) / size


@lru_cache(maxsize=16)
def _compiled(cable_quad: tuple[int, ...], n: int, d: int) -> Programs:
    return Programs(cable_quad, n, d)


def bound_programs(W: FloatArray, space: TensionSpace, w: FloatArray) -> Programs:
    """The compiled programs of this topology, bound to (W, T, w)."""
    topology = tuple(int(q) for q in space.cable_quad)
    return _compiled(topology, len(space.max_thrust), len(w)).bind(W, space, w)
