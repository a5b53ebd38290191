"""The bearing formation's post-step for N copies, compiled: sensing, observation, scores.

After the physics of a control period, :class:`FormationStage` turns the true states of
copies ``rows`` (:class:`~multilift.envs.sim.formation_sim.FormationReadout`) into what
each copy's env returns: the true bearings and ranges (eq. 1 of
:mod:`~multilift.envs.models.bearing`), the measured ones (the noise its env drew, the
field of view), the observation, the bearing and manoeuvre errors (the kernel of B, paper
eq. 3), the separations and obstacle clearances, the termination code and the reward
terms. The single env runs it with N = 1, the batch
(:class:`~multilift.envs.systems.formation_vector.FormationVectorEnv`) on every copy in
one call, so they are bit-identical.

The numbers are those of the numpy post-step the env had before: the compiled code does
its operations in numpy's order (:mod:`~multilift.envs.models.numpy_order`: numpy's
pairwise sums, its axis reductions one element after the other), calls LAPACK's
``gelsd`` with numpy's ``rcond`` and BLAS as numpy's ``@`` and ``norm`` do, and leaves
the transcendental functions whose SIMD versions in numpy differ from libm's in the last
bit (atan2, cos, sin, exp) to numpy's ufuncs,
applied to the whole batch between the compiled passes. Python's ``x ** 2`` is libm's
``pow``, not always ``x * x``: the reward kernels call ``pow`` with a run-time exponent.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from multilift.configs.formation_schema import ManoeuvreConfig
from multilift.envs.core.termination import TERMINATION_CODES, TERMINATION_REASONS
from multilift.envs.models import JIT
from multilift.envs.models.formation import FormationModel
from multilift.envs.models.numpy_order import nan_min, nan_to_num1, norm3, pairwise_sum
from multilift.envs.sim.formation_sim import FormationReadout

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Entries of an agent's observation before its bearing slots, and per slot.
OWN_WIDTH, SLOT_WIDTH = 13, 8
# The termination codes the stage writes.
_TIME_LIMIT, _DIVERGED, _QUAD_QUAD, _QUAD_GROUND, _TRACKING, _QUAD_OBSTACLE = (
    TERMINATION_CODES[reason] for reason in ("time_limit", "diverged", "crash:quad_quad",
                                             "crash:quad_ground", "tracking_error",
                                             "crash:quad_obstacle"))
#: Index of each scalar of a copy in :attr:`FormationStage.scores`.
BEARING_ERROR, MANOEUVRE_ERROR, MIN_DISTANCE, MIN_CLEARANCE = 0, 1, 2, 3
#: ``info`` names of the reward terms, in :attr:`FormationStage.terms` order.
REWARD_TERMS = ("reward_alive", "reward_bearing", "reward_manoeuvre", "reward_effort",
                "reward_bearing_coarse")
_REASONS = np.array([TERMINATION_REASONS.get(c) for c in range(max(TERMINATION_REASONS) + 1)],
                    dtype=object)  # code -> name
_MIN_EDGE_LENGTH_M = 1e-9  # as :data:`~multilift.envs.models.bearing.MIN_EDGE_LENGTH_M`


class FormationStage:
    """The post-step of N formation copies of one config, and its arrays (a row per copy).

    Args:
        readout: The copies' state readout.
        model: The formation's nominal model (graph, desired bearings, obstacles).
        slots: Per agent, the indices of its measured edges padded with -1 (n, K).
        params: The scalars of the task, :func:`stage_params`.
        obs_low: Lower bound of one agent's observation (agent width,).
        obs_high: Upper bound of one agent's observation (agent width,).
        weights: Reward weights (alive, bearing, manoeuvre, effort, bearing_coarse).
        command: The copies' loaded commands (N, n, 4), reported in ``info``.
        saturated: The copies' saturation flags (N, n), reported in ``info``.
    """

    def __init__(self, readout: FormationReadout, model: FormationModel, slots: IntArray,
                 params: FloatArray, obs_low: ArrayLike, obs_high: ArrayLike,
                 weights: FloatArray, command: FloatArray,
                 saturated: NDArray[np.bool_]) -> None:
        self.readout = readout
        num, n, m = readout.time.shape[0], model.n, model.m
        self.model, self.slots, self.params = model, slots, params
        self.obs_low = np.asarray(obs_low, dtype=np.float64)
        self.obs_high = np.asarray(obs_high, dtype=np.float64)
        self.weights = np.asarray(weights, dtype=np.float64)
        self.command, self.saturated = command, saturated
        self.origin = np.zeros((num, 3))
        self.effort_action = np.zeros((num, 4 * n))
        self.noise_bearing, self.noise_range = np.zeros((num, m, 3)), np.zeros((num, m))
        #: Each copy's desired bearings (N, m, 3): the model's, or an episode's own goal
        #: (a place assignment, a morph), set by its env before each post-step.
        self.desired = np.repeat(model.desired_bearings[None], num, axis=0)
        self.yaw, self.cos_yaw, self.sin_yaw = (np.zeros((num, n)) for _ in range(3))
        self.true_bearings, self.bearings = np.zeros((num, m, 3)), np.zeros((num, m, 3))
        self.true_ranges, self.ranges = np.zeros((num, m)), np.zeros((num, m))
        self.visible = np.zeros((num, m), dtype=np.bool_)
        self.finite = np.zeros(num, dtype=np.bool_)
        self.out_of_view = np.zeros(num, dtype=np.int64)
        self.code = np.zeros(num, dtype=np.int64)
        self.scores = np.zeros((num, 4))
        self.exp_args = np.zeros((num, 4))
        self.terms = np.zeros((num, 5))
        self.reward = np.zeros(num)
        self.obs = np.zeros((num, n * self.obs_low.shape[0]), dtype=np.float32)
        self._all = np.arange(num, dtype=np.int64)

    def run(self, rows: IntArray) -> None:
        """Post-step of copies ``rows`` (their noise and effort actions already set)."""
        whole = rows.size == self._all.size
        sel: slice | IntArray = slice(None) if whole else rows
        r = self.readout
        r.read(rows)
        args = r.yaw_args[sel]
        yaw = np.arctan2(args[..., 0], args[..., 1])
        self.yaw[sel], self.cos_yaw[sel], self.sin_yaw[sel] = yaw, np.cos(yaw), np.sin(yaw)
        model = self.model
        post_step(rows, r.time, r.pos, r.vel, r.omega, r.contacts, self.yaw, self.cos_yaw,
                  self.sin_yaw, self.origin, self.noise_bearing, self.noise_range,
                  self.effort_action, model.edges, self.slots, self.desired,
                  model.obstacle_centers, model.obstacle_radii, self.params, self.obs_low,
                  self.obs_high, self.true_bearings, self.true_ranges, self.bearings,
                  self.ranges, self.visible, self.finite, self.out_of_view, self.code,
                  self.scores, self.exp_args, self.obs)
        w = self.weights
        terms = np.empty((rows.size, 5))
        terms[:, 0] = w[0]
        terms[:, 1:] = w[1:] * np.exp(self.exp_args[sel])
        code = self.code[sel]
        terms[(code != 0) & (code != _TIME_LIMIT)] = 0.0  # a crash earns nothing
        self.terms[sel] = terms
        # The coarse bearing term last: with its default weight 0 the sum is unchanged.
        self.reward[sel] = (((terms[:, 0] + terms[:, 1]) + terms[:, 2]) + terms[:, 3]) \
            + terms[:, 4]

    def info(self, rows: IntArray, clipped: NDArray[np.bool_]) -> dict[str, np.ndarray]:
        """The ``info`` of copies ``rows`` as arrays over them (``clipped``: per row).

        Keys as :class:`~multilift.envs.systems.formation.BearingFormationEnv`'s ``info``;
        ``termination`` holds objects (the names), ``termination_code`` int64.
        """
        code = self.code[rows]
        terms = self.terms[rows]
        scores = self.scores[rows]
        return {
            "time": self.readout.time[rows],
            "bearing_error": scores[:, BEARING_ERROR],
            "manoeuvre_error": scores[:, MANOEUVRE_ERROR],
            "out_of_view": self.out_of_view[rows],
            "visible": self.visible[rows],
            "min_distance_m": scores[:, MIN_DISTANCE],
            "min_obstacle_clearance_m": scores[:, MIN_CLEARANCE],
            "command": self.command[rows],
            "thrust": self.readout.thrust[rows],
            "saturated": clipped | self.saturated[rows].any(axis=1),
            "action_clipped": clipped.copy(),
            "termination": _REASONS[code],
            "termination_code": code,
            **{name: terms[:, k] for k, name in enumerate(REWARD_TERMS)},
            "reward": self.reward[rows],
        }


def stage_params(model: FormationModel, manoeuvre: ManoeuvreConfig | None, max_speed: float,
                 max_distance: float, duration: float, widths: dict[str, float],
                 noise: tuple[float, float], observe_position: bool = True) -> FloatArray:
    """The task's scalars as the kernel reads them (:data:`_P_NAMES` order).

    Among them the exponent 2 of the reward kernels, read at run time so that the
    compiler keeps libm's ``pow`` (Python's ``**``) instead of turning it into ``x * x``.

    Args:
        model: The formation model (field of view, agents).
        manoeuvre: The config's ``task.manoeuvre`` or None.
        max_speed: ``quadrotor.max_velocity``, m/s.
        max_distance: ``task.max_distance_m``, m.
        duration: ``task.duration_s``, s.
        widths: The reward widths (``bearing``, ``manoeuvre_m_s``, ``effort``,
            ``bearing_coarse``).
        noise: Bearing noise (rad) and range noise (m).
        observe_position: Whether the observation holds each agent's position (else
            zeros there).
    """
    fov = model.fov_half_angle
    p = np.zeros(len(_P_NAMES))
    p[_P_HAS_FOV] = fov is not None
    p[_P_COS_FOV] = np.cos(fov) if fov is not None else 0.0
    if manoeuvre is not None:
        p[_P_HAS_MAN] = 1.0
        p[_P_MAN_START] = manoeuvre.start_time_s
        p[_P_MAN_VEL:_P_MAN_VEL + 3] = manoeuvre.velocity
        p[_P_MAN_YAW_RATE] = float(np.deg2rad(manoeuvre.yaw_rate_deg_s))
        p[_P_MAN_SCALE_RATE] = manoeuvre.scale_rate
    p[_P_VMAX], p[_P_RMAX] = max_speed, model.max_yaw_rate
    p[_P_MAX_DISTANCE], p[_P_DURATION] = max_distance, duration
    p[_P_W_BEARING] = widths["bearing"]
    p[_P_W_MANOEUVRE] = widths["manoeuvre_m_s"]
    p[_P_W_EFFORT] = widths["effort"]
    p[_P_W_BEARING_COARSE] = widths["bearing_coarse"]
    p[_P_SIGMA], p[_P_RANGE_SIGMA] = noise
    p[_P_TWO] = 2.0
    p[_P_SHOW_POSITION] = 1.0 if observe_position else 0.0
    return p


_P_NAMES = ("has_fov", "cos_fov", "has_man", "man_start", "man_vx", "man_vy", "man_vz",
            "man_yaw_rate", "man_scale_rate", "vmax", "rmax", "max_distance", "duration",
            "w_bearing", "w_manoeuvre", "w_effort", "sigma", "range_sigma", "two",
            "w_bearing_coarse", "show_position")
(_P_HAS_FOV, _P_COS_FOV, _P_HAS_MAN, _P_MAN_START, _P_MAN_VEL, _, _, _P_MAN_YAW_RATE,
 _P_MAN_SCALE_RATE, _P_VMAX, _P_RMAX, _P_MAX_DISTANCE, _P_DURATION, _P_W_BEARING,
 _P_W_MANOEUVRE, _P_W_EFFORT, _P_SIGMA, _P_RANGE_SIGMA, _P_TWO,
 _P_W_BEARING_COARSE, _P_SHOW_POSITION) = range(len(_P_NAMES))
_SCALE_RATE_SCALE = 0.2  # 1/s: the config's bound on the manoeuvre's scale rate


@nb.njit(**JIT)
def manoeuvre_error(pos: np.ndarray, vel: np.ndarray, omega: np.ndarray,
                    man_vel: np.ndarray, yaw_rate: float, scale_rate: float) -> float:
    """:func:`~multilift.envs.models.formation.kernel_projection_error` of one copy.

    The projection of q_dot on the five trivial motions (least squares, LAPACK ``gelsd``
    as numpy's ``lstsq``) minus the manoeuvre's kernel velocities (paper eq. 3), RMS per
    agent, m/s; ``omega`` is the body rate (its z entry is the yaw rate).
    """
    n = pos.shape[0]
    center = np.zeros(3)
    for i in range(n):  # numpy's mean over axis 0: rows added one after the other
        for a in range(3):
            center[a] += pos[i, a]
    for a in range(3):
        center[a] /= n
    t = np.zeros((4 * n, 5))
    qdot = np.empty(4 * n)
    want = np.empty(4 * n)
    for i in range(n):
        rx, ry, rz = pos[i, 0] - center[0], pos[i, 1] - center[1], pos[i, 2] - center[2]
        cx, cy, cz = 0.0 * rz - 1.0 * ry, 1.0 * rx - 0.0 * rz, 0.0 * ry - 0.0 * rx  # e3 x r
        o = 4 * i
        for a in range(3):
            t[o + a, a] = 1.0
        t[o, 3], t[o + 1, 3], t[o + 2, 3], t[o + 3, 3] = cx, cy, cz, 1.0
        t[o, 4], t[o + 1, 4], t[o + 2, 4] = rx, ry, rz
        for a in range(3):
            qdot[o + a] = vel[i, a]
        qdot[o + 3] = omega[i, 2]
        want[o] = (man_vel[0] + yaw_rate * cx) + scale_rate * rx
        want[o + 1] = (man_vel[1] + yaw_rate * cy) + scale_rate * ry
        want[o + 2] = (man_vel[2] + yaw_rate * cz) + scale_rate * rz
        want[o + 3] = yaw_rate
    coef = np.linalg.lstsq(t, qdot, np.finfo(np.float64).eps * (4 * n))[0]
    diff = np.dot(t, coef) - want
    return np.sqrt(np.dot(diff, diff)) / np.sqrt(float(n))


@nb.njit(**JIT)
def post_step(rows: np.ndarray, time: np.ndarray, pos: np.ndarray, vel: np.ndarray,
              omega: np.ndarray, contacts: np.ndarray, yaw: np.ndarray, cos_yaw: np.ndarray,
              sin_yaw: np.ndarray, origin: np.ndarray, noise_bearing: np.ndarray,
              noise_range: np.ndarray, effort_action: np.ndarray, edges: np.ndarray,
              slots: np.ndarray, desired: np.ndarray, obstacle_centers: np.ndarray,
              obstacle_radii: np.ndarray, p: np.ndarray, obs_low: np.ndarray,
              obs_high: np.ndarray, true_bearings: np.ndarray, true_ranges: np.ndarray,
              bearings: np.ndarray, ranges: np.ndarray, visible: np.ndarray,
              finite: np.ndarray, out_of_view: np.ndarray, code: np.ndarray,
              scores: np.ndarray, exp_args: np.ndarray, obs: np.ndarray) -> None:
    """Sensing, observation, errors, termination and the reward kernels' arguments.

    Per copy e of ``rows``, from its state row (``yaw`` and its cos and sin evaluated by
    numpy) and its drawn noise: the true and measured bearings and ranges, ``visible``,
    the observation, ``scores`` (RMS bearing error, manoeuvre error, m/s, smallest
    separation and obstacle clearance, m), ``out_of_view``, the termination ``code`` and
    ``exp_args``: the arguments of the bearing, manoeuvre, effort and coarse bearing
    kernels' exp.
    ``desired`` holds each copy's desired bearings (N, m, 3).
    """
    n, m = pos.shape[1], edges.shape[0]
    man_vel, ref = np.zeros(3), np.zeros(3)
    diff, squares = np.empty(3 * m), np.empty(4 * n)
    for e in rows:
        t = time[e]
        ok = bool(np.all(np.isfinite(pos[e])))
        finite[e] = ok
        _true_bearings(pos[e], yaw[e], cos_yaw[e], sin_yaw[e], edges, desired[e],
                       true_bearings[e], true_ranges[e])
        out_of_view[e] = _measure(true_bearings[e], true_ranges[e], noise_bearing[e],
                                  noise_range[e], p, bearings[e], ranges[e], visible[e])
        # The manoeuvre now (zero before its start) and the reference point.
        active = p[_P_HAS_MAN] != 0.0 and not t < p[_P_MAN_START] - 1e-9
        yaw_rate = p[_P_MAN_YAW_RATE] if active else 0.0
        scale_rate = p[_P_MAN_SCALE_RATE] if active else 0.0
        since = max(0.0, t - p[_P_MAN_START])
        for a in range(3):
            man_vel[a] = p[_P_MAN_VEL + a] if active else 0.0
            ref[a] = (origin[e, a] + p[_P_MAN_VEL + a] * since if p[_P_HAS_MAN] != 0.0
                      else origin[e, a])
        _observe(pos[e], vel[e], cos_yaw[e], sin_yaw[e], ref, man_vel, yaw_rate, scale_rate,
                 slots, desired[e], bearings[e], ranges[e], visible[e], p, obs_low, obs_high,
                 obs[e])
        for k in range(m):
            for a in range(3):
                d = true_bearings[e, k, a] - desired[e, k, a]
                diff[3 * k + a] = d * d
        err = np.sqrt(pairwise_sum(diff, 0, 3 * m) / max(m, 1))
        e_m = (manoeuvre_error(pos[e], vel[e], omega[e], man_vel, yaw_rate, scale_rate)
               if ok else np.inf)
        scores[e, BEARING_ERROR], scores[e, MANOEUVRE_ERROR] = err, e_m
        scores[e, MIN_DISTANCE], scores[e, MIN_CLEARANCE] = _separations(
            pos[e], obstacle_centers, obstacle_radii)
        code[e] = _termination(pos[e], ok, contacts[e], ref, t, p)
        # The reward kernels' arguments: -(e / w)^2 (Python's pow) and -|a|^2 / (n w).
        for c in range(4 * n):
            squares[c] = effort_action[e, c] * effort_action[e, c]
        effort = pairwise_sum(squares, 0, 4 * n) / n
        exp_args[e, 0] = -math.pow(err / p[_P_W_BEARING], p[_P_TWO])
        exp_args[e, 1] = -math.pow(e_m / p[_P_W_MANOEUVRE], p[_P_TWO])
        exp_args[e, 2] = -effort / p[_P_W_EFFORT]
        exp_args[e, 3] = -err / p[_P_W_BEARING_COARSE]  # Laplace: a slope down to zero


@nb.njit(**JIT)
def _true_bearings(pos: np.ndarray, yaw: np.ndarray, cos_yaw: np.ndarray,
                   sin_yaw: np.ndarray, edges: np.ndarray, desired: np.ndarray,
                   bearings: np.ndarray, ranges: np.ndarray) -> None:
    """True bearings beta_ij = R_i^T p_ij / d_ij (eq. 1) and ranges d_ij of one copy.

    On positions made finite (``np.nan_to_num``); where a bearing is undefined
    (coincident agents, a yaw not finite: a crash already) every bearing is zero.
    """
    undefined = not np.all(np.isfinite(yaw))
    for k in range(edges.shape[0]):
        i, j = edges[k, 0], edges[k, 1]
        rx = nan_to_num1(pos[j, 0]) - nan_to_num1(pos[i, 0])
        ry = nan_to_num1(pos[j, 1]) - nan_to_num1(pos[i, 1])
        rz = nan_to_num1(pos[j, 2]) - nan_to_num1(pos[i, 2])
        d = norm3(rx, ry, rz)
        ranges[k] = d
        undefined = undefined or d < _MIN_EDGE_LENGTH_M
        g0, g1, g2 = rx / d, ry / d, rz / d
        c, s = cos_yaw[i], sin_yaw[i]
        bearings[k, 0] = (c * g0 + s * g1) + 0.0 * g2
        bearings[k, 1] = (-s * g0 + c * g1) + 0.0 * g2
        bearings[k, 2] = (0.0 * g0 + 0.0 * g1) + g2
    if undefined:
        for k in range(edges.shape[0]):
            for a in range(3):
                bearings[k, a] = desired[k, a] * 0.0


@nb.njit(**JIT)
def _measure(true_bearings: np.ndarray, true_ranges: np.ndarray, noise_bearing: np.ndarray,
             noise_range: np.ndarray, p: np.ndarray, bearings: np.ndarray,
             ranges: np.ndarray, visible: np.ndarray) -> int:
    """What one copy's agents measure: noise, then the field of view; true bearings unseen.

    The bearing noise is added to the unit vector, which is normalised again; a range
    with noise is kept >= 0. An unseen bearing and its range read zero.
    """
    sigma, range_sigma = p[_P_SIGMA], p[_P_RANGE_SIGMA]
    has_fov, cos_fov = p[_P_HAS_FOV] != 0.0, p[_P_COS_FOV]
    unseen = 0
    for k in range(true_bearings.shape[0]):
        b0, b1, b2 = true_bearings[k, 0], true_bearings[k, 1], true_bearings[k, 2]
        if has_fov and not b0 >= cos_fov * norm3(b0, b1, b2):
            unseen += 1
        if sigma > 0:
            b0 += sigma * noise_bearing[k, 0]
            b1 += sigma * noise_bearing[k, 1]
            b2 += sigma * noise_bearing[k, 2]
            d = norm3(b0, b1, b2)
            b0, b1, b2 = b0 / d, b1 / d, b2 / d
        r = true_ranges[k]
        if range_sigma > 0:
            r = r + range_sigma * noise_range[k]
            if r < 0.0:
                r = 0.0
        seen = not has_fov or b0 >= cos_fov * norm3(b0, b1, b2)
        visible[k] = seen
        bearings[k, 0] = b0 if seen else 0.0
        bearings[k, 1] = b1 if seen else 0.0
        bearings[k, 2] = b2 if seen else 0.0
        ranges[k] = r if seen else 0.0
    return unseen


@nb.njit(**JIT)
def _observe(pos: np.ndarray, vel: np.ndarray, cos_yaw: np.ndarray, sin_yaw: np.ndarray,
             ref: np.ndarray, man_vel: np.ndarray, yaw_rate: float, scale_rate: float,
             slots: np.ndarray, desired: np.ndarray, bearings: np.ndarray,
             ranges: np.ndarray, visible: np.ndarray, p: np.ndarray, obs_low: np.ndarray,
             obs_high: np.ndarray, obs: np.ndarray) -> None:
    """One copy's observation (the env docstring's layout), clipped to its bounds, float32."""
    width = obs_low.shape[0]
    vmax, dmax = p[_P_VMAX], p[_P_MAX_DISTANCE]
    span = 2.0 * dmax
    row = np.empty(width)
    for i in range(pos.shape[0]):
        for a in range(3):
            row[a] = vel[i, a] / vmax
            row[5 + a] = (pos[i, a] - ref[a]) / dmax * p[_P_SHOW_POSITION]
            row[8 + a] = man_vel[a] / vmax
        row[3], row[4] = cos_yaw[i], sin_yaw[i]
        row[11], row[12] = yaw_rate / p[_P_RMAX], scale_rate / _SCALE_RATE_SCALE
        for s in range(slots.shape[1]):
            k = slots[i, s]
            has = 1.0 if k >= 0 else 0.0
            kk = k if k >= 0 else 0
            base = OWN_WIDTH + SLOT_WIDTH * s
            for a in range(3):
                row[base + a] = bearings[kk, a] * has
                row[base + 3 + a] = desired[kk, a] * has
            row[base + 6] = 1.0 if (visible[kk] and k >= 0) else 0.0
            row[base + 7] = ranges[kk] / span * has
        for c in range(width):
            v = row[c]
            if v < obs_low[c]:
                v = obs_low[c]
            elif v > obs_high[c]:
                v = obs_high[c]
            obs[i * width + c] = v


@nb.njit(**JIT)
def _separations(pos: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> tuple[float,
                                                                                    float]:
    """Smallest distance between two agents and from an agent to an obstacle's surface, m.

    inf where there is none; NaN if a position is NaN.
    """
    n = pos.shape[0]
    gap = np.inf
    for i in range(n):
        for j in range(n):
            if i != j:
                gap = nan_min(gap, norm3(pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1],
                                           pos[i, 2] - pos[j, 2]))
    clear = np.inf
    for i in range(n):
        for k in range(radii.shape[0]):
            dx, dy = pos[i, 0] - centers[k, 0], pos[i, 1] - centers[k, 1]
            clear = nan_min(clear, np.sqrt(dx * dx + dy * dy) - radii[k])
    return gap, clear


@nb.njit(**JIT)
def _termination(pos: np.ndarray, finite: bool, contacts: np.ndarray, ref: np.ndarray,
                 t: float, p: np.ndarray) -> int:
    """One copy's termination code: divergence, crashes, too far, time limit, else 0."""
    far = 0.0
    for i in range(pos.shape[0]):
        far = max(far, norm3(pos[i, 0] - ref[0], pos[i, 1] - ref[1], pos[i, 2] - ref[2]))
    if not finite:
        return _DIVERGED
    if contacts[1]:
        return _QUAD_QUAD
    if contacts[0]:
        return _QUAD_GROUND
    if contacts[2]:
        return _QUAD_OBSTACLE
    if far > p[_P_MAX_DISTANCE]:
        return _TRACKING
    if t >= p[_P_DURATION] - 1e-9:
        return _TIME_LIMIT
    return 0
