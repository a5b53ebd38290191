"""Model predictive control of a bearing formation (paper: Erskine et al., ICRA 2021), OSQP.

Objective (paper, eqs. 5-8), over the horizon k = 1..N_p of the control period dt:

    O = O_beta + O_M + O_u,
    O_beta = sum_k Q_beta |beta_hat(k) - beta*|^2   (Q_beta at k = N_p: the high terminal
                                                     weight ``terminal_weight``),
    O_M    = sum_k Q_M |u(k-1) - u_M|^2              (u_M: the manoeuvre's kernel velocities,
                                                     paper eq. 3; zero before the manoeuvre),
    O_u    = sum_k Q_u |u(k-1) - u(k-2)|^2           (u(-1): the last command applied),

with Q_beta = 75, Q_M = 25, Q_u = 5 (``configs/controllers/bearing.yaml``). The paper names
the three objectives and their weights but not e_M and e_u; the two choices above keep
them distinct (O_M the manoeuvre, O_u the input's smoothness). Inputs u = (v*, r*)
(m/s, rad/s) of the ``velocity`` level; the prediction is the bearing kinematics
beta_dot = B(q) q_dot linearised at the present state (B of
:mod:`multilift.envs.models.bearing`, a constant-Jacobian prediction re-linearised each
step), so the problem is a QP:

- input constraints: |v*_a| <= v_max per axis, |r*| <= r_max;
- field of view: e_x . beta_hat_ij(k) >= cos(alpha) for every edge seen now (its
  observer's camera cone narrowed by ``fov_margin_deg``, at most by half the gap between
  the goal's widest bearing and the cone's edge; linear in u), soft with weight
  ``slack_weight``;
- collisions: n_ij . (p_hat_i(k) - p_hat_j(k)) >= d_safe for agents closer than
  ``neighbour_radius_m`` (n_ij the present unit direction: a separating half-space, linear
  in u; d_safe plus ``collision_margin_m``), the same from each obstacle's axis
  (clearance >= d_safe / 2), and the floor (p_hat_z(k) >= ``min_altitude_m``), soft.

Decentralized (default): each agent optimises only its own inputs (4 N_p variables) over
the edges it takes part in, assuming that its neighbours follow the plans they sent at the
previous step (one-hop communication, a Jacobi iteration of distributed MPC), the condensed
QP above. Centralized (``centralized: true``): one QP over every agent's inputs, by default
in the sparse form of :mod:`multilift.controllers.bearing_sparse_qp` (inputs and states,
8 n N_p variables, block-banded); ``qp_form: condensed`` solves the same problem over the
4 n N_p inputs alone (dense, slower from n of about 4 on). Both condensed QPs are
assembled over the running sums of the inputs, the plan's displacements X (the same
number of variables; each bearing term and soft row then touches one step), and in the
fixed pattern solved over them, where OSQP's KKT matrix is sparse
(:mod:`multilift.controllers.bearing_fixed_qp`).
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
import osqp
import scipy.sparse as sp
from numpy.typing import NDArray

from multilift.configs.formation_schema import FormationConfig
from multilift.controllers import bearing_sparse_qp as sqp
from multilift.controllers.base import Controller, Measurement
from multilift.controllers.bearing_fixed_qp import (
    REGULARISATION,
    SETTINGS,
    FixedPatternQP,
    RowSlots,
    WarmSolver,
    cumulative,
    differences,
    kron,
    times_c,
    times_d,
)
from multilift.controllers.formation_gains import BearingMPCGains, resolve_gains
from multilift.envs.models.bearing import kernel_velocities
from multilift.envs.models.formation import FormationModel, FormationReference

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
_E3 = np.array([0.0, 0.0, 1.0])


def _edge_jacobians(model: FormationModel, beta: FloatArray, ranges: FloatArray,
                    yaws: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Blocks of B per edge: d beta / d u_observer (m, 3, 4) and d beta / d u_target (m, 3, 4).

    From the measured bearing and range: R_i^T P(g) / d = P(beta) R_i^T / d.
    """
    m = model.m
    obs = model.edges[:, 0]
    c, s = np.cos(yaws[obs]), np.sin(yaws[obs])
    rot_t = np.zeros((m, 3, 3))  # R_i^T
    rot_t[:, 0, 0], rot_t[:, 0, 1], rot_t[:, 1, 0], rot_t[:, 1, 1] = c, s, -s, c
    rot_t[:, 2, 2] = 1.0
    proj = np.eye(3)[None] - beta[:, :, None] * beta[:, None, :]
    inv_d = np.where(ranges > 0, 1.0 / np.maximum(ranges, 1e-9), 0.0)
    block = np.einsum("kab,kbc->kac", proj, rot_t) * inv_d[:, None, None]
    d_obs = np.zeros((m, 3, 4))
    d_obs[:, :, :3] = -block
    d_obs[:, :, 3] = -np.cross(_E3, beta)
    d_tgt = np.zeros((m, 3, 4))
    d_tgt[:, :, :3] = block
    return d_obs, d_tgt


class BearingMPC(Controller):
    """The registered ``bearing-mpc`` baseline; outputs (n, 4): v* (m/s) and r* (rad/s).

    Args:
        model: The formation's nominal model (graph, goal, field of view, obstacles,
            limits, control period).
        gains: The weights and options.
    """

    action_level = "velocity"

    def __init__(self, model: FormationModel, gains: BearingMPCGains) -> None:
        self.model, self.gains = model, gains
        n_p = gains.horizon
        self._weights = np.full(n_p, gains.q_bearing)
        self._weights[-1] = gains.terminal_weight
        diff = np.eye(n_p) - np.eye(n_p, k=-1)  # u(k) - u(k-1)
        inputs = gains.q_manoeuvre * np.eye(4 * n_p) + gains.q_input * kron(diff.T @ diff,
                                                                             np.eye(4))
        self._input_hessian = times_d(times_d(inputs, n_p).T, n_p)  # D^T H D, over X
        self._cos_fov = self._planned_cone(model.desired_bearings)
        self._slot_cache: dict[tuple[int, ...], RowSlots] = {}
        self.solve_times: list[float] = []
        self.solve_cpu_times: list[float] = []
        self.reset()

    def _planned_cone(self, goal: FloatArray) -> float | None:
        """Cosine of the cone the plans keep bearings in, for goal bearings (m, 3).

        The camera's cone narrowed by ``fov_margin``, but never narrower than halfway
        between the goal's widest bearing and the camera's edge (the goal must stay
        feasible: the goal is the reference's, which a place assignment or a morph moves).
        """
        half = self.model.fov_half_angle
        if half is None:
            return None
        widest = float(np.max(np.arccos(np.clip(goal[:, 0], -1, 1))))
        margin = min(self.gains.fov_margin, 0.5 * (half - widest))
        return float(np.cos(half - margin))

    @classmethod
    def from_config(cls, cfg: FormationConfig,
                    gains: Mapping[str, Any] | None = None) -> BearingMPC:
        """Build from a formation config and gain overrides (else the shipped gains)."""
        return cls(FormationModel.from_config(cfg),
                   resolve_gains("bearing-mpc", BearingMPCGains, gains))

    def reset(self) -> None:
        """Forget the plans, the last command, the solvers, the solve times and failures.

        ``solve_times`` holds each QP's wall time (s), ``solve_cpu_times`` the CPU time of
        this thread (s; what a shared, loaded machine does not inflate).

        ``failures`` counts QPs OSQP did not solve to its tolerance (a finite last iterate
        is still used; otherwise the agents hover).
        """
        self._plans = np.zeros((self.model.n, self.gains.horizon, 4))
        self._last = np.zeros((self.model.n, 4))
        self._qps: dict[tuple[int, ...], FixedPatternQP] = {}
        self._sparse_qp: tuple[sqp.TripletPattern, sqp.TripletPattern, WarmSolver] | None \
            = None
        self.solve_times, self.solve_cpu_times = [], []
        self.failures = 0

    def compute(  # type: ignore[override]  # a formation's reference, not a trajectory's
        self, measurement: Measurement, reference: FormationReference
    ) -> FloatArray:
        """Commands (n, 4): the first input of each agent's plan (its QP's solution)."""
        model = self.model
        seen = np.asarray(measurement["visible"], dtype=bool)
        beta = np.asarray(measurement["bearings"], dtype=float)
        ranges = np.asarray(measurement["ranges"], dtype=float) * seen
        yaws = np.asarray(measurement["yaw"], dtype=float)
        pos = np.asarray(measurement["quad_pos"], dtype=float)
        self._cos_fov = self._planned_cone(reference.bearings)
        jac = _edge_jacobians(model, beta, ranges, yaws)
        u_m = kernel_velocities(pos, reference.center, reference.velocity, reference.yaw_rate,
                                reference.scale_rate)
        plans = self._plans.copy()
        sparse = self.gains.centralized and self.gains.qp_form == "sparse"
        groups = [np.arange(model.n)] if self.gains.centralized else [
            np.array([i]) for i in range(model.n)]
        for agents in groups:
            start_cpu = time.thread_time()  # a system call: outside the wall time
            start = time.perf_counter()
            plans[agents] = self._solve_sparse(beta, seen, jac, pos, u_m, reference.bearings) \
                if sparse else self._solve(agents, beta, seen, jac, pos, u_m, reference.bearings)
            self.solve_times.append(time.perf_counter() - start)
            self.solve_cpu_times.append(time.thread_time() - start_cpu)
        # Shifted plans are what the neighbours assume next step.
        self._plans = np.concatenate([plans[:, 1:], plans[:, -1:]], axis=1)
        self._last = plans[:, 0].copy()
        return plans[:, 0].copy()

    # ------------------------------------------------------------------ the QP
    def _slots(self, agents: NDArray[np.int64]) -> RowSlots:
        """Every soft row the QP over ``agents`` may need (cached per group)."""
        key = tuple(int(a) for a in agents)
        if key not in self._slot_cache:
            self._slot_cache[key] = RowSlots.of(self.model, agents, self._cos_fov is not None)
        return self._slot_cache[key]

    def _solve(self, agents: NDArray[np.int64], beta: FloatArray, seen: NDArray[np.bool_],
               jac: tuple[FloatArray, FloatArray], pos: FloatArray, u_m: FloatArray,
               beta_d: FloatArray) -> FloatArray:
        """Plans (len(agents), N_p, 4) of the QP over ``agents``' inputs.

        Assembled over their displacements X, X_a(k) = sum_{l<=k} u_a(l) (the predicted
        p_hat_a(k+1) = p_a + dt X_a(k)), stacked agent-major then step then input, where
        each bearing term and soft row involves one step (``bearing_fixed_qp``).
        """
        model, g = self.model, self.gains
        n_p, dt, na = g.horizon, model.dt, agents.size
        nv = 4 * n_p * na
        index = {int(a): k for k, a in enumerate(agents)}
        d_obs, d_tgt = jac
        edges = model.edges
        slots = self._slots(agents)
        moved = dt * np.cumsum(self._plans, axis=1)  # what the last plans move, (n, N_p, 4)
        # Soft rows in their slots (N_p rows each): an inactive slot keeps a zero row
        # and low = -inf.
        soft = np.zeros((n_p * slots.count, nv))
        lows = np.full(n_p * slots.count, -np.inf)
        # Prediction of the edges' bearings: beta_hat(k) = const(k) + dt sum_a B_a X_a(k);
        # its weighted squares couple agents a, b at one step k: dt^2 W_k B_a^T B_b.
        coupling = np.zeros((na, na, 4, 4))
        q_x = np.zeros((na, n_p, 4))
        step_rows = np.arange(n_p)
        for slot, e in enumerate(slots.edges):
            if not seen[e]:
                continue
            i, j = int(edges[e, 0]), int(edges[e, 1])
            const = np.repeat(beta[e][None], n_p, axis=0)
            parts = []  # (agent slot, its block of B (3, 4))
            for agent, blk in ((i, d_obs[e]), (j, d_tgt[e])):
                if agent in index:
                    parts.append((index[agent], blk))
                else:  # a neighbour following its last plan
                    const += moved[agent] @ blk.T
            resid = self._weights[:, None] * (const - beta_d[e])  # (N_p, 3)
            rows = n_p * slot + step_rows  # its cone's rows, if any
            for a, blk_a in parts:
                q_x[a] += dt * resid @ blk_a
                if self._cos_fov is not None:  # row k: dt e_x . B_a X_a(k)
                    soft[rows[:, None], 4 * (n_p * a + step_rows)[:, None] + np.arange(4)] \
                        = dt * blk_a[0]
                for b, blk_b in parts:
                    coupling[a, b] += blk_a.T @ blk_b
            if self._cos_fov is not None:  # observer's camera: e_x . beta_hat >= cos
                lows[rows] = self._cos_fov - const[:, 0]
        p_mat = dt * dt * np.einsum("kl,k,abcd->akcbld", np.eye(n_p), self._weights,
                                    coupling).reshape(nv, nv)
        # Manoeuvre and smoothness of each agent's own inputs (U = D X: q_X = D^T q_U).
        q_u = np.repeat(-g.q_manoeuvre * u_m[agents][:, None], n_p, axis=1)
        q_u[:, 0] -= g.q_input * self._last[agents]  # u(-1)
        q_x += times_d(q_u.reshape(na, -1), n_p).reshape(na, n_p, 4)
        for a in range(na):
            sl = slice(4 * n_p * a, 4 * n_p * (a + 1))
            p_mat[sl, sl] += self._input_hessian
        self._collision_rows(agents, index, pos, slots, moved, soft, lows)
        return self._osqp(agents, slots, p_mat, q_x.ravel(), soft, lows,
                          cumulative(self._plans[agents].ravel(), n_p))

    def _displacement(self, agent: int, index: dict[int, int], direction: FloatArray,
                      moved: FloatArray, nv: int) -> tuple[FloatArray, FloatArray]:
        """Direction . (p_hat_agent(k+1) - p_agent) = const + rows @ X: (N_p,), (N_p, nv).

        The agent's own displacements if it is optimised, else its last plan's (a
        constant, from ``moved``).
        """
        n_p = self.gains.horizon
        rows = np.zeros((n_p, nv))
        if agent in index:
            k = np.arange(n_p)
            rows[k[:, None], 4 * (n_p * index[agent] + k)[:, None] + np.arange(3)] = \
                self.model.dt * direction
            return np.zeros(n_p), rows
        return moved[agent, :, :3] @ direction, rows

    def _separations(self, agents: Iterable[int], pos: FloatArray
                     ) -> tuple[list[tuple[int, int, FloatArray, float]],
                                list[tuple[int, int, FloatArray, float]]]:
        """Separating half-spaces, linearised at the present positions.

        Returns:
            Pairs (i, j, n, low): n . (x_i(k) - x_j(k)) >= low for close agents, and
            singles (i, c, n, low): n . x_i(k) >= low for the floor (c = -1) and close
            obstacles (c their index; x the displacement from the present position, m).
        """
        model, g = self.model, self.gains
        agents = list(agents)
        pairs = []
        close = np.linalg.norm(pos[agents, None] - pos[None], axis=2) < g.neighbour_radius_m
        for i, j in sorted({(min(i, j), max(i, j)) for k, i in enumerate(agents)
                            for j in np.flatnonzero(close[k]).tolist() if j != i}):
            normal = (pos[i] - pos[j]) / max(np.linalg.norm(pos[i] - pos[j]), 1e-9)
            pairs.append((i, j, normal, model.safety_distance + g.collision_margin_m
                          - float(normal @ (pos[i] - pos[j]))))
        singles = []
        reach = model.max_speed * model.dt * g.horizon  # the most a plan descends
        for agent in agents:
            if pos[agent, 2] - reach < model.min_altitude:  # the floor, when reachable
                singles.append((agent, -1, _E3, model.min_altitude - pos[agent, 2]))
            for k, (c, r) in enumerate(zip(model.obstacle_centers, model.obstacle_radii,
                                           strict=True)):
                rel = pos[agent, :2] - c
                dist = np.linalg.norm(rel)
                if dist - r > g.neighbour_radius_m:
                    continue
                normal = np.array([*(rel / max(dist, 1e-9)), 0.0])
                singles.append((agent, k, normal, r + model.safety_distance / 2 - dist))
        return pairs, singles

    def _collision_rows(self, agents: NDArray[np.int64], index: dict[int, int],
                        pos: FloatArray, slots: RowSlots, moved: FloatArray,
                        soft: FloatArray, lows: FloatArray) -> None:
        """The active separating half-spaces, into their slots of ``soft`` and ``lows``.

        ``moved`` (n, N_p, 4): what each agent's last plan moves it by, m.
        """
        n_p = self.gains.horizon
        nv = 4 * n_p * agents.size
        pairs, singles = self._separations(index, pos)
        for i, j, normal, low in pairs:
            ci, ri = self._displacement(i, index, normal, moved, nv)
            cj, rj = self._displacement(j, index, normal, moved, nv)
            slot = slots.pairs[i, j]
            soft[n_p * slot: n_p * (slot + 1)] = ri - rj
            lows[n_p * slot: n_p * (slot + 1)] = low - ci + cj
        for agent, which, normal, low in singles:
            c0, single = self._displacement(agent, index, normal, moved, nv)
            slot = slots.singles[agent, which]
            soft[n_p * slot: n_p * (slot + 1)] = single
            lows[n_p * slot: n_p * (slot + 1)] = low - c0

    def _solve_sparse(self, beta: FloatArray, seen: NDArray[np.bool_],
                      jac: tuple[FloatArray, FloatArray], pos: FloatArray, u_m: FloatArray,
                      beta_d: FloatArray) -> FloatArray:
        """Plans (n, N_p, 4) of the centralized QP in its sparse form (states as variables).

        ``fixed`` pattern: every edge's terms and every pair's, floor and obstacle rows
        (inactive: zero, low = -inf), one OSQP instance updated; ``dynamic``: the active
        ones, OSQP set up anew.
        """
        model, g = self.model, self.gains
        fixed = g.qp_pattern == "fixed"
        layout = sqp.SparseLayout(model.n, g.horizon)
        prob = sqp.SparseProblem(layout)
        sqp.add_bearing_terms(prob, model.edges, seen, jac, beta, beta_d, self._weights,
                              self._cos_fov, every_edge=fixed)
        sqp.add_input_terms(prob, g.q_manoeuvre, g.q_input, u_m, self._last)
        pairs, singles = self._separations(range(model.n), pos)
        if fixed:
            pairs, singles = self._every_separation(pairs, singles)
        for rows, others in ((pairs, True), (singles, False)):
            if rows:
                cols = list(zip(*rows, strict=True))
                sqp.add_position_rows(prob, np.array(cols[0]),
                                      np.array(cols[1]) if others else None,
                                      np.array(cols[2]), np.array(cols[3]))
        bound = np.array([model.max_speed] * 3 + [model.max_yaw_rate])
        p_trip, q_full, a_trip, low, high = sqp.assemble(prob, model.dt, bound,
                                                         g.slack_weight)
        nz = q_full.size
        guess = np.zeros(nz)
        guess[:layout.size] = sqp.warm_start(layout, self._plans, model.dt)
        if fixed:
            if self._sparse_qp is None:
                patterns = (sqp.TripletPattern(*p_trip[:2], (nz, nz)),
                            sqp.TripletPattern(*a_trip[:2], (low.size, nz)))
                self._sparse_qp = (*patterns, WarmSolver(
                    patterns[0].matrix(patterns[0].data(*p_trip)),
                    patterns[1].matrix(patterns[1].data(*a_trip))))
            p_pat, a_pat, solver = self._sparse_qp
            x, solved = solver.solve(p_pat.data(*p_trip), q_full, a_pat.data(*a_trip), low,
                                     high, guess)
            self.failures += not solved
        else:
            x = self._run_osqp(sqp.to_csc(p_trip, (nz, nz)), q_full,
                               sqp.to_csc(a_trip, (low.size, nz)), low, high, guess)
        if x is None:
            return np.zeros((model.n, g.horizon, 4))
        return np.clip(sqp.inputs(layout, x[:layout.size]), -bound, bound)

    def _every_separation(self, pairs: list[tuple[int, int, FloatArray, float]],
                          singles: list[tuple[int, int, FloatArray, float]]
                          ) -> tuple[list[tuple[int, int, FloatArray, float]],
                                     list[tuple[int, int, FloatArray, float]]]:
        """Every pair's and every agent's floor and obstacle half-space, in a fixed order.

        The active ones of ``pairs`` and ``singles``; the others unbounded (low = -inf), so
        their coefficients do not matter: a unit normal, which OSQP's scaling (computed
        once, on the first QP) then suits to a row that becomes active (zero rows there
        cost about 1.4x the ADMM iterations at the p95, measured at n = 8).
        """
        n, unit = self.model.n, np.ones(3) / np.sqrt(3.0)
        every_pair = {(i, j): (i, j, unit, -np.inf) for i in range(n) for j in range(i + 1, n)}
        every_pair.update({(i, j): (i, j, normal, low) for i, j, normal, low in pairs})
        every_single = {(a, c): (a, c, unit, -np.inf) for a in range(n)
                        for c in range(-1, len(self.model.obstacle_radii))}
        every_single.update({(a, c): (a, c, normal, low) for a, c, normal, low in singles})
        return list(every_pair.values()), list(every_single.values())

    def _osqp(self, agents: NDArray[np.int64], slots: RowSlots, p_mat: FloatArray,
              q_vec: FloatArray, soft: FloatArray, lows: FloatArray,
              guess: FloatArray) -> FloatArray:
        """Solve with input bounds and the soft rows (one slack each); plans (na, N_p, 4).

        ``p_mat``, ``q_vec``, ``soft`` and ``guess`` (the shifted plans of the previous
        step, the warm start) are over the displacements X. ``fixed`` pattern: the
        group's OSQP instance over X, every slot's rows kept (inactive ones with
        low = -inf); ``dynamic``: OSQP set up anew on the active rows, over the inputs
        U = D X (X = C U: P_U = C^T P C, q_U = C^T q, S_U = S C).
        """
        model, g = self.model, self.gains
        nv = p_mat.shape[0]
        bound = np.tile([model.max_speed] * 3 + [model.max_yaw_rate], nv // 4)
        if g.qp_pattern == "fixed":
            key = tuple(int(a) for a in agents)
            if key not in self._qps:
                self._qps[key] = FixedPatternQP(slots.mask(agents, g.horizon), bound,
                                                g.slack_weight, g.horizon)
            x, solved = self._qps[key].solve(p_mat, q_vec, soft, lows, guess)
            self.failures += not solved
            x = None if x is None else differences(x, g.horizon)
        else:
            active = np.isfinite(lows)
            x = self._osqp_anew(times_c(times_c(p_mat, g.horizon).T, g.horizon),
                                times_c(q_vec, g.horizon), times_c(soft[active], g.horizon),
                                lows[active], bound, differences(guess, g.horizon))
        na = nv // (4 * g.horizon)
        if x is None:
            return np.zeros((na, g.horizon, 4))
        return np.clip(x[:nv], -bound, bound).reshape(na, g.horizon, 4)

    def _osqp_anew(self, p_mat: FloatArray, q_vec: FloatArray, soft: FloatArray,
                   lows: FloatArray, bound: FloatArray, guess: FloatArray
                   ) -> FloatArray | None:
        """The condensed QP on the rows ``soft``, OSQP set up for it (``dynamic``)."""
        g = self.gains
        nv, ns = p_mat.shape[0], soft.shape[0]
        q_full = np.concatenate([q_vec, np.full(ns, g.slack_weight)])
        low = np.concatenate([-bound, lows, np.zeros(ns)])
        high = np.concatenate([bound, np.full(2 * ns, np.inf)])
        p_top = sp.csc_matrix(np.triu(p_mat + REGULARISATION * np.eye(nv)))
        eye_v, eye_s = sp.identity(nv, format="csc"), sp.identity(ns, format="csc")
        p_full = sp.block_diag([p_top, g.slack_weight * eye_s], format="csc")
        a_full = sp.bmat([[eye_v, None], [sp.csc_matrix(soft), eye_s], [None, eye_s]],
                         format="csc")
        return self._run_osqp(p_full, q_full, a_full, low, high,
                              np.concatenate([guess, np.zeros(ns)]))

    def _run_osqp(self, p_full: sp.csc_matrix, q_full: FloatArray, a_full: sp.csc_matrix,
                  low: FloatArray, high: FloatArray, guess: FloatArray) -> FloatArray | None:
        """OSQP's solution warm-started at ``guess``, or None if it is not finite.

        A QP not solved to the tolerance counts in ``failures`` (its last iterate is used).
        """
        solver = osqp.OSQP()
        solver.setup(p_full, q_full, a_full, low, high, **SETTINGS)
        solver.warm_start(x=guess)
        res = solver.solve(raise_error=False)
        if res.info.status not in ("solved", "solved inaccurate"):
            self.failures += 1
        if res.x is None or not np.all(np.isfinite(res.x)):
            return None
        return res.x
