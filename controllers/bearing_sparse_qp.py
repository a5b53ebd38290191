"""The centralized bearing-formation MPC as a sparse QP: states as variables, block-banded.

The condensed QP of :mod:`multilift.controllers.bearing_mpc` eliminates the states
(p_hat(k) = p + dt sum_{l<k} u(l)), which makes its Hessian and constraint rows dense in all
4 n N_p inputs. Here the displacements x(k) = q_hat(k) - q(0), k = 1..N_p, stay variables
with the dynamics as equalities (paper: the single-integrator model q_dot = u of the
velocity level),

    x(1) - dt u(0) = 0,    x(k+1) - x(k) - dt u(k) = 0,

so every cost term and constraint touches one or two steps: the bearing error of edge
(i, j) at step k (beta + J_e [x_i(k), x_j(k)], J_e the edge's two blocks of B), the
field-of-view and collision rows at step k, the smoothness u(k) - u(k-1). Variables are
ordered step-major, [u(0), x(1), u(1), x(2), ...] with all agents in each block, so the
KKT matrix is block-banded and OSQP's sparse factorisation costs O(N_p) blocks instead
of O(N_p^3). The same problem as the condensed form (its plans agree to the solver's
tolerance, tested).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from multilift.controllers.bearing_fixed_qp import REGULARISATION

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
Triplets = tuple[IntArray, IntArray, FloatArray]


@dataclass(frozen=True)
class SparseLayout:
    """Indices of the sparse QP's variables (step-major).

    Attributes:
        n: Agents.
        horizon: N_p.
    """

    n: int
    horizon: int

    @property
    def size(self) -> int:
        """Number of inputs and states: 8 n N_p."""
        return 8 * self.n * self.horizon

    def u(self, step: int | IntArray, agent: int | IntArray,
          coord: int | IntArray) -> IntArray:
        """Index of input ``coord`` (0-2 velocity, 3 yaw rate) of ``agent`` at ``step``."""
        return np.asarray(8 * self.n * np.asarray(step) + 4 * np.asarray(agent)
                          + np.asarray(coord), dtype=np.int64)

    def x(self, step: int | IntArray, agent: int | IntArray,
          coord: int | IntArray) -> IntArray:
        """Index of displacement ``coord`` of ``agent`` at step ``step`` + 1 (x(1)..x(N_p))."""
        return self.u(step, agent, coord) + 4 * self.n


class SparseProblem:
    """Triplets of the sparse QP's Hessian and soft rows, filled term by term.

    Args:
        layout: The variables' indices.
    """

    def __init__(self, layout: SparseLayout) -> None:
        self.layout = layout
        self._p: tuple[list[IntArray], list[IntArray], list[FloatArray]] = ([], [], [])
        self.q = np.zeros(layout.size)
        self._a: tuple[list[IntArray], list[IntArray], list[FloatArray]] = ([], [], [])
        self.lows: list[FloatArray] = []
        self.rows = 0

    def add_hessian(self, cols: IntArray, blocks: FloatArray) -> None:
        """Add blocks (k, d, d) on the variables cols (k, d) to the Hessian."""
        d = cols.shape[1]
        self._p[0].append(np.repeat(cols, d, axis=1).ravel())
        self._p[1].append(np.tile(cols, (1, d)).ravel())
        self._p[2].append(blocks.ravel())

    def add_entries(self, rows: IntArray, cols: IntArray, value: float) -> None:
        """Add ``value`` at (rows, cols) of the Hessian (give both triangles)."""
        self._p[0].append(np.asarray(rows, dtype=np.int64))
        self._p[1].append(np.asarray(cols, dtype=np.int64))
        self._p[2].append(np.full(len(rows), value))

    def add_rows(self, cols: IntArray, coefs: FloatArray, lows: FloatArray) -> None:
        """Add soft rows coefs (k, d) . z[cols (k, d)] >= lows (k,)."""
        k, d = cols.shape
        self._a[0].append(np.repeat(self.rows + np.arange(k), d))
        self._a[1].append(cols.ravel())
        self._a[2].append(coefs.ravel())
        self.lows.append(np.asarray(lows, dtype=float).ravel())
        self.rows += k

    def hessian_triplets(self) -> Triplets:
        """The Hessian's (rows, cols, values), duplicates not summed."""
        if not self._p[0]:
            return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
        return (np.concatenate(self._p[0]), np.concatenate(self._p[1]),
                np.concatenate(self._p[2]))

    def soft_triplets(self) -> tuple[Triplets, FloatArray]:
        """The soft rows' (rows, cols, values), duplicates not summed, and lower bounds."""
        if not self.rows:
            return (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)), np.zeros(0)
        return ((np.concatenate(self._a[0]), np.concatenate(self._a[1]),
                 np.concatenate(self._a[2])), np.concatenate(self.lows))


def dynamics(layout: SparseLayout, dt: float) -> sp.csc_matrix:
    """Equality rows (4 n N_p, size): x(k+1) - x(k) - dt u(k) = 0, with x(0) = 0.

    Args:
        layout: The variables' indices.
        dt: Control period, s.
    """
    n, n_p = layout.n, layout.horizon
    k, a, c = (g.ravel() for g in np.meshgrid(np.arange(n_p), np.arange(n), np.arange(4),
                                              indexing="ij"))
    row = np.arange(k.size)
    rows = [row, row]
    cols = [layout.x(k, a, c), layout.u(k, a, c)]
    vals = [np.ones(k.size), np.full(k.size, -dt)]
    later = k > 0
    rows.append(row[later])
    cols.append(layout.x(k[later] - 1, a[later], c[later]))
    vals.append(-np.ones(int(later.sum())))
    return sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(k.size, layout.size))


def add_bearing_terms(prob: SparseProblem, edges: IntArray, seen: NDArray[np.bool_],
                      jac: tuple[FloatArray, FloatArray], beta: FloatArray,
                      beta_d: FloatArray, weights: FloatArray,
                      cos_fov: float | None, every_edge: bool = False) -> None:
    """Bearing error sum_k w_k |beta + J_e x(k) - beta*|^2 and the cone rows, per edge.

    Args:
        prob: The problem to fill.
        edges: The sensing graph (m, 2).
        seen: The edges seen now (m,).
        jac: d beta / d q of observer and target (m, 3, 4) each, at the present state.
        beta: Measured bearings (m, 3).
        beta_d: Desired bearings (m, 3).
        weights: Q_beta per step (N_p,), the terminal weight last.
        cos_fov: Cosine of the planned cone's half angle, or None (no camera cone).
        every_edge: Terms of every edge, an unseen one's zero and its cone rows relaxed
            (low = -inf), so that the pattern does not change; else the seen edges only.
    """
    active = np.arange(edges.shape[0]) if every_edge else np.flatnonzero(seen)
    if active.size == 0:
        return
    on = seen[active].astype(float)  # 0: an unseen edge kept in the pattern
    n_p = prob.layout.horizon
    jac_e = np.concatenate([jac[0][active], jac[1][active]], axis=2)  # (k, 3, 8)
    steps = np.arange(n_p)
    coords = np.arange(4)
    obs, tgt = edges[active, 0], edges[active, 1]
    # cols (k, N_p, 8): the observer's then the target's displacement at each step.
    cols = np.concatenate([
        prob.layout.x(steps[None, :, None], obs[:, None, None], coords[None, None]),
        prob.layout.x(steps[None, :, None], tgt[:, None, None], coords[None, None])], axis=2)
    gram = on[:, None, None] * np.einsum("kai,kaj->kij", jac_e, jac_e)  # J^T J (k, 8, 8)
    prob.add_hessian(cols.reshape(-1, 8), weights[None, :, None, None] * gram[:, None])
    lin = on[:, None] * np.einsum("kai,ka->ki", jac_e, beta[active] - beta_d[active])
    np.add.at(prob.q, cols.reshape(-1, 8), (weights[None, :, None] * lin[:, None]).reshape(
        -1, 8))
    if cos_fov is not None:  # observer's camera: e_x . (beta + J_e x(k)) >= cos
        coefs = np.broadcast_to((on[:, None] * jac_e[:, 0])[:, None], (active.size, n_p, 8))
        lows = np.where(on > 0, cos_fov - beta[active, 0], -np.inf)
        prob.add_rows(cols.reshape(-1, 8), coefs.reshape(-1, 8), np.repeat(lows, n_p))


def add_input_terms(prob: SparseProblem, q_manoeuvre: float, q_input: float,
                    u_m: FloatArray, last: FloatArray) -> None:
    """Q_M |u(k) - u_M|^2 + Q_u |u(k) - u(k-1)|^2 of every agent, with u(-1) = ``last``.

    Args:
        prob: The problem to fill.
        q_manoeuvre: Q_M.
        q_input: Q_u.
        u_m: Manoeuvre inputs (n, 4).
        last: Last commands applied (n, 4).
    """
    lay = prob.layout
    n, n_p = lay.n, lay.horizon
    k, a, c = (g.ravel() for g in np.meshgrid(np.arange(n_p), np.arange(n), np.arange(4),
                                              indexing="ij"))
    now = lay.u(k, a, c)
    # Diagonal: Q_M + Q_u (u(k) - u(k-1)) + Q_u (u(k+1) - u(k)) except at the last step.
    diag = q_manoeuvre + q_input * np.where(k < n_p - 1, 2.0, 1.0)
    prob.add_hessian(now[:, None], diag[:, None, None])
    later = k > 0
    before = lay.u(k[later] - 1, a[later], c[later])
    prob.add_entries(now[later], before, -q_input)
    prob.add_entries(before, now[later], -q_input)
    prob.q[now] -= q_manoeuvre * u_m[a, c]
    first = k == 0
    prob.q[now[first]] -= q_input * last[a[first], c[first]]


def add_position_rows(prob: SparseProblem, agents: IntArray, others: IntArray | None,
                      normals: FloatArray, lows: FloatArray) -> None:
    """Rows n . (x_agent(k) - x_other(k))[:3] >= low at every step (x_other = 0 if None).

    Args:
        prob: The problem to fill.
        agents: Agents (r,).
        others: Second agents (r,), or None (an obstacle, the floor).
        normals: Directions (r, 3).
        lows: Lower bounds (r,), repeated over the steps.
    """
    if agents.size == 0:
        return
    n_p = prob.layout.horizon
    steps, xyz = np.arange(n_p), np.arange(3)
    cols = prob.layout.x(steps[None, :, None], agents[:, None, None], xyz[None, None])
    coefs = np.broadcast_to(normals[:, None], cols.shape)
    if others is not None:
        cols = np.concatenate([cols, prob.layout.x(steps[None, :, None],
                                                   others[:, None, None], xyz[None, None])],
                              axis=2)
        coefs = np.concatenate([coefs, -coefs], axis=2)
    d = cols.shape[2]
    prob.add_rows(cols.reshape(-1, d), coefs.reshape(-1, d), np.repeat(lows, n_p))


def assemble(prob: SparseProblem, dt: float, bound: FloatArray, slack_weight: float,
             ) -> tuple[Triplets, FloatArray, Triplets, FloatArray, FloatArray]:
    """OSQP's (P upper triangle, q, A, l, u) with one slack per soft row, P and A as triplets.

    Args:
        prob: The filled problem.
        dt: Control period, s.
        bound: Input bounds per agent (4,): m/s and rad/s.
        slack_weight: Linear and quadratic weight of the slacks.
    """
    lay = prob.layout
    size, (soft, soft_low) = lay.size, prob.soft_triplets()
    ns, nd = prob.rows, 4 * lay.n * lay.horizon  # soft rows; dynamics rows = inputs
    k, a, c = (g.ravel() for g in np.meshgrid(np.arange(lay.horizon), np.arange(lay.n),
                                              np.arange(4), indexing="ij"))
    inputs = lay.u(k, a, c)
    slacks = size + np.arange(ns)
    hess = prob.hessian_triplets()
    p_rows = np.concatenate([hess[0], np.arange(size), slacks])
    p_cols = np.concatenate([hess[1], np.arange(size), slacks])
    p_vals = np.concatenate([hess[2], np.full(size, REGULARISATION), np.full(ns, slack_weight)])
    upper = p_rows <= p_cols
    dyn = dynamics(lay, dt).tocoo()
    a_rows = np.concatenate([dyn.row, nd + np.arange(nd), 2 * nd + soft[0],
                             2 * nd + np.arange(ns), 2 * nd + ns + np.arange(ns)])
    a_cols = np.concatenate([dyn.col, inputs, soft[1], slacks, slacks])
    a_vals = np.concatenate([dyn.data, np.ones(nd), soft[2], np.ones(2 * ns)])
    box = bound[c]
    low = np.concatenate([np.zeros(nd), -box, soft_low, np.zeros(ns)])
    high = np.concatenate([np.zeros(nd), box, np.full(2 * ns, np.inf)])
    q_full = np.concatenate([prob.q, np.full(ns, slack_weight)])
    return ((p_rows[upper], p_cols[upper], p_vals[upper]), q_full,
            (a_rows, a_cols, a_vals), low, high)


class TripletPattern:
    """A CSC pattern fixed by the first triplets' positions (duplicates summed).

    Args:
        rows: Row of each triplet.
        cols: Column of each triplet.
        shape: The matrix's shape.
    """

    def __init__(self, rows: IntArray, cols: IntArray, shape: tuple[int, int]) -> None:
        self._keys = np.asarray(cols, dtype=np.int64) * shape[0] + rows
        unique, self._slot = np.unique(self._keys, return_inverse=True)
        counts = np.bincount(unique // shape[0], minlength=shape[1])
        self.nnz = unique.size
        self._indices = (unique % shape[0]).astype(np.int32)
        self._indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
        self.shape = shape

    def data(self, rows: IntArray, cols: IntArray, vals: FloatArray) -> FloatArray:
        """The stored values (nnz,) of triplets at the pattern's positions.

        Raises:
            ValueError: If the triplets' positions are not the pattern's.
        """
        keys = np.asarray(cols, dtype=np.int64) * self.shape[0] + rows
        if not np.array_equal(keys, self._keys):
            raise ValueError("the triplets' positions differ from the fixed pattern's")
        return np.bincount(self._slot, weights=vals, minlength=self.nnz).astype(float)

    def matrix(self, data: FloatArray) -> sp.csc_matrix:
        """The CSC matrix with ``data`` as its values (explicit zeros kept)."""
        return sp.csc_matrix((data, self._indices.copy(), self._indptr.copy()),
                             shape=self.shape)


def to_csc(triplets: Triplets, shape: tuple[int, int]) -> sp.csc_matrix:
    """A CSC matrix of triplets (rows, cols, values), duplicates summed."""
    return sp.csc_matrix((triplets[2], (triplets[0], triplets[1])), shape=shape)


def warm_start(layout: SparseLayout, plans: FloatArray, dt: float) -> FloatArray:
    """Variables of ``plans`` (n, N_p, 4): the inputs and the displacements they give."""
    z = np.zeros(layout.size)
    disp = dt * np.cumsum(plans, axis=1)  # x(k+1) = dt sum_{l<=k} u(l)
    k, a, c = (g.ravel() for g in np.meshgrid(np.arange(layout.horizon), np.arange(layout.n),
                                              np.arange(4), indexing="ij"))
    z[layout.u(k, a, c)] = plans[a, k, c]
    z[layout.x(k, a, c)] = disp[a, k, c]
    return z


def inputs(layout: SparseLayout, z: FloatArray) -> FloatArray:
    """Plans (n, N_p, 4) from the variables ``z``."""
    k, a, c = np.meshgrid(np.arange(layout.horizon), np.arange(layout.n), np.arange(4),
                          indexing="ij")
    return z[layout.u(k, a, c)].transpose(1, 0, 2)
