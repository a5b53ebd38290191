"""The condensed bearing-formation QP in a fixed sparsity pattern: OSQP set up once.

The QP of :mod:`multilift.controllers.bearing_mpc` over inputs U (nv,), with one slack s per
soft row,

    min 1/2 U^T P U + q^T U + w (1^T s + 1/2 |s|^2)
    s.t. -bound <= U <= bound,   S U + s >= low,   s >= 0,

keeps every row it may ever need (each field-of-view, collision, obstacle and floor row
of the agents it plans for), an inactive one relaxed to low = -OSQP_INFTY with a zero row
(its slack is then 0 at the optimum, the same solution as without the row). OSQP solves it
over the plan's displacements X = C U instead, X_a(k) = sum_{l<=k} u_a(l) (C the
cumulative sums of each agent's inputs; U = D X, u(k) = X(k) - X(k-1)): the same
minimiser, with a much sparser KKT matrix. Each soft row k is a direction times the
displacement at step k, so it touches X(k) alone; the bearing terms' Gram matrix
kron(cum^T W cum, M) becomes kron(W, M), one step's displacements coupled; the smoothness
terms couple steps up to two apart; the input bounds become rows X(k) - X(k-1). P's upper
triangle and S D are stored with explicit zeros wherever an entry may be nonzero, so each
step only updates OSQP's values (``Px``, ``Ax``, ``q``, ``l``) and warm-starts it: the
scaling and the KKT's symbolic factorisation are done once. :class:`RowSlots` lists those
rows, and where each may be nonzero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from multilift.envs.models.formation import FormationModel

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: OSQP's settings, shared with the QP set up anew each step (``qp_pattern: dynamic``).
SETTINGS = {"verbose": False, "eps_abs": 1e-4, "eps_rel": 1e-4, "max_iter": 4000,
            "polishing": False}
#: Regularisation added to P's diagonal (P is only positive semi-definite).
REGULARISATION = 1e-6
#: OSQP's tolerances over X, as a multiple of ``SETTINGS``': the residuals over X stop at
#: plans about 10x farther from the exact ones than over U at the same tolerance (first
#: inputs 0.013 against 0.0003 off, recorded states of ``formation/obstacle``); a tenth
#: brings them to 0.0003-0.0014 (median ADMM iterations 50 -> 75 at n = 10).
TOLERANCE_OVER_X = 0.1
#: Most steps apart of two displacements P over X couples (Q_u's second differences).
HESSIAN_BAND = 2


def _positions(pattern: sp.csc_matrix) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Row and column of each stored entry of ``pattern``, in OSQP's (CSC) order."""
    cols = np.repeat(np.arange(pattern.shape[1]), np.diff(pattern.indptr))
    return pattern.indices.astype(np.int64), cols


def times_d(mat: FloatArray, horizon: int) -> FloatArray:
    """``mat @ D``, over the last axis (U's, agent-major then step then input): in X.

    Column X_a(k) is column u_a(k) less column u_a(k+1), as u(k) = X(k) - X(k-1).
    """
    steps = mat.reshape(*mat.shape[:-1], mat.shape[-1] // (4 * horizon), horizon, 4)
    out = steps.copy()
    out[..., :-1, :] -= steps[..., 1:, :]
    return out.reshape(mat.shape)


def times_c(mat: FloatArray, horizon: int) -> FloatArray:
    """``mat @ C``, over the last axis (X's): in terms of U rather than X.

    Column u_a(l) is the sum of columns X_a(k), k >= l, as X(k) = sum_{l<=k} u(l).
    """
    steps = mat.reshape(*mat.shape[:-1], mat.shape[-1] // (4 * horizon), horizon, 4)
    return np.flip(np.cumsum(np.flip(steps, axis=-2), axis=-2), axis=-2).reshape(mat.shape)


def cumulative(u: FloatArray, horizon: int) -> FloatArray:
    """X = C U (nv,): each agent's displacements, the running sums of its inputs U."""
    return u.reshape(-1, horizon, 4).cumsum(axis=1).ravel()


def differences(x: FloatArray, horizon: int) -> FloatArray:
    """U = D X (nv,): each agent's inputs, the steps of its displacements X."""
    return np.diff(x.reshape(-1, horizon, 4), axis=1, prepend=0.0).ravel()


def hessian_mask(agents: int, horizon: int) -> BoolArray:
    """Where P over X (nv, nv) may be nonzero, for ``agents`` of ``horizon`` steps.

    An agent's own displacements up to ``HESSIAN_BAND`` steps apart, and any two agents'
    at the same step.
    """
    k = np.arange(horizon)
    band = np.abs(k[:, None] - k[None]) <= HESSIAN_BAND
    own = kron(np.eye(agents), kron(band, np.ones((4, 4))))
    same_step = kron(np.ones((agents, agents)), kron(np.eye(horizon), np.ones((4, 4))))
    return (own + same_step) > 0


class FixedPatternQP:
    """One OSQP instance for a QP whose soft rows over X may be nonzero where ``mask`` is.

    Args:
        mask: Where the soft rows S D may be nonzero (rows, nv); :meth:`RowSlots.mask`.
        bound: Input bounds (nv,): m/s and rad/s.
        slack_weight: Linear and quadratic weight w of the slacks.
        horizon: N_p, steps per agent.
    """

    def __init__(self, mask: BoolArray, bound: FloatArray, slack_weight: float,
                 horizon: int) -> None:
        ns, nv = mask.shape
        self.nv, self.ns, self.bound, self.horizon = nv, ns, bound, horizon
        self._slack_weight = slack_weight
        eye_s = sp.identity(ns, format="csc")
        p_pattern = sp.block_diag([sp.csc_matrix(np.triu(hessian_mask(nv // 4 // horizon,
                                                                      horizon))), eye_s],
                                  format="csc")
        steps = sp.csc_matrix(times_d(np.eye(nv), horizon))  # the inputs' rows: U = D X
        a_pattern = sp.bmat([[steps, None], [sp.csc_matrix(mask.astype(float)), eye_s],
                             [None, eye_s]], format="csc")
        p_pattern.sort_indices()
        a_pattern.sort_indices()
        rows, cols = _positions(p_pattern)
        top = cols < nv  # P's block on X: entries (rows, cols) of the dense P over X
        self._p_flat = rows[top] * nv + cols[top]
        self._p_data = p_pattern.data.astype(float) * slack_weight
        rows, cols = _positions(a_pattern)
        soft = (rows >= nv) & (rows < nv + ns) & (cols < nv)
        self._a_slots = np.flatnonzero(soft)
        self._a_flat = (rows[soft] - nv) * nv + cols[soft]
        self._a_data = a_pattern.data.astype(float)
        self._a_data[self._a_slots] = 0.0
        self._solver = WarmSolver(p_pattern, a_pattern, TOLERANCE_OVER_X)

    def solve(self, p_mat: FloatArray, q_vec: FloatArray, soft: FloatArray, low: FloatArray,
              guess: FloatArray) -> tuple[FloatArray | None, bool]:
        """Displacements X (nv,) solving the QP (None if not finite), and whether OSQP did.

        Args:
            p_mat: Hessian over X (nv, nv), symmetric, zero outside :func:`hessian_mask`.
            q_vec: Linear cost over X (nv,).
            soft: Soft rows over X (rows, nv), zero outside ``mask``.
            low: Their lower bounds (rows,), -inf where a row is inactive.
            guess: Warm start (nv,): the shifted previous plan's displacements.
        """
        nv, ns, w = self.nv, self.ns, self._slack_weight
        p_data = self._p_data.copy()
        p_data[:self._p_flat.size] = (p_mat + REGULARISATION * np.eye(nv)).ravel()[
            self._p_flat]
        a_data = self._a_data.copy()
        a_data[self._a_slots] = soft.ravel()[self._a_flat]
        x, solved = self._solver.solve(
            p_data, np.concatenate([q_vec, np.full(ns, w)]), a_data,
            np.concatenate([-self.bound, low, np.zeros(ns)]),
            np.concatenate([self.bound, np.full(2 * ns, np.inf)]),
            np.concatenate([guess, np.zeros(ns)]))
        return (None if x is None else x[:nv]), solved


class WarmSolver:
    """OSQP set up on the first QP of a fixed pattern, then updated and warm-started.

    Args:
        p_pattern: P's upper triangle (CSC), every entry that may be nonzero stored.
        a_pattern: A (CSC), likewise.
        tolerance: OSQP's ``eps_abs`` and ``eps_rel`` as a multiple of ``SETTINGS``'.
    """

    def __init__(self, p_pattern: sp.csc_matrix, a_pattern: sp.csc_matrix,
                 tolerance: float = 1.0) -> None:
        self._p_pattern, self._a_pattern = p_pattern, a_pattern
        self._tolerance = tolerance
        self._solver: osqp.OSQP | None = None
        self._failed = False

    def solve(self, p_data: FloatArray, q: FloatArray, a_data: FloatArray, low: FloatArray,
              high: FloatArray, guess: FloatArray) -> tuple[FloatArray | None, bool]:
        """OSQP's solution (None if not finite), and whether it solved to the tolerance.

        Args:
            p_data: P's stored values, in the pattern's order.
            q: Linear cost.
            a_data: A's stored values.
            low: Lower bounds of A's rows (-inf: none).
            high: Upper bounds (inf: none).
            guess: Warm start of the variables: the shifted previous plan (the multipliers
                are the previous solve's, unless it failed).
        """
        if self._solver is None:
            self._solver = osqp.OSQP()
            self._p_pattern.data, self._a_pattern.data = p_data, a_data
            self._solver.setup(self._p_pattern, q, self._a_pattern, low, high, **(SETTINGS | {
                eps: self._tolerance * SETTINGS[eps] for eps in ("eps_abs", "eps_rel")}))
        else:
            self._solver.update(q=q, l=low, u=high, Px=p_data, Ax=a_data)
        if self._failed:
            self._solver.warm_start(x=guess, y=np.zeros(low.size))
        else:
            self._solver.warm_start(x=guess)
        res = self._solver.solve(raise_error=False)
        solved = res.info.status in ("solved", "solved inaccurate")
        self._failed = not solved
        if res.x is None or not np.all(np.isfinite(res.x)):
            return None, solved
        return res.x, solved


def kron(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Kronecker product of two matrices (numpy's, without its generality's overhead)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return (a[:, None, :, None] * b[None, :, None, :]).reshape(
        a.shape[0] * b.shape[0], a.shape[1] * b.shape[1])


@dataclass(frozen=True)
class RowSlots:
    """Every soft row a condensed QP over some agents may need, N_p rows per slot.

    Attributes:
        edges: The edges touching the agents (their bearing terms; with a camera cone,
            edge ``edges[s]`` owns slot s).
        pairs: Slot of each pair (i, j), i < j, of an agent and any other.
        singles: Slot of each agent's floor (a, -1) and obstacle c (a, c) rows.
        members: The optimised agents each slot's rows touch.
    """

    edges: tuple[int, ...]
    pairs: dict[tuple[int, int], int]
    singles: dict[tuple[int, int], int]
    members: tuple[tuple[int, ...], ...]

    @classmethod
    def of(cls, model: FormationModel, agents: NDArray[np.int64], cone: bool) -> RowSlots:
        """The slots of ``agents`` in ``model`` (edge slots only with a camera ``cone``)."""
        mine = [int(a) for a in agents]
        edges = tuple(e for e in range(model.m) if {int(v) for v in model.edges[e]} & {*mine})
        members = [tuple(a for a in mine if a in model.edges[e]) for e in edges] if cone \
            else []
        pairs: dict[tuple[int, int], int] = {}
        for i, j in sorted({(min(i, j), max(i, j)) for i in mine for j in range(model.n)
                            if j != i}):
            pairs[i, j] = len(members)
            members.append(tuple(a for a in mine if a in (i, j)))
        singles: dict[tuple[int, int], int] = {}
        for agent in sorted(mine):
            for which in range(-1, len(model.obstacle_radii)):
                singles[agent, which] = len(members)
                members.append((agent,))
        return cls(edges, pairs, singles, tuple(members))

    @property
    def count(self) -> int:
        """Number of slots."""
        return len(self.members)

    def mask(self, agents: NDArray[np.int64], horizon: int) -> BoolArray:
        """Where the soft rows over X (N_p count, 4 N_p len(agents)) may be nonzero.

        Row k of a slot touches the displacements X(k) of its optimised agents.
        """
        step = kron(np.eye(horizon), np.ones((1, 4))) > 0  # (N_p, 4 N_p)
        column = {int(a): k for k, a in enumerate(agents)}
        out = np.zeros((self.count * horizon, 4 * horizon * agents.size), dtype=bool)
        for s, members in enumerate(self.members):
            for agent in members:
                a = column[agent]
                out[horizon * s: horizon * (s + 1), 4 * horizon * a: 4 * horizon * (a + 1)] \
                    = step
        return out
