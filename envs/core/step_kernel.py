"""One compiled call per env step: action map, onboard loops, physics, and the post-step.

For each copy of a system (one for a single env, N for the batched fast path) the
kernel clips and maps the normalised action to a physical command
(:class:`~multilift.envs.core.action_map.ActionMap`'s affine map), runs the control period
through :func:`~multilift.envs.sim.onboard.run_substeps` (onboard loops and
``mj_step``; at ``fidelity="analytic"`` through
:func:`~multilift.envs.analytic.period.run_period`, the taut-cable model, with the slack
flag), reads the true state and the measurement into rows
(:mod:`~multilift.envs.sim.readout`), adds the measurement noise drawn by the env,
computes the controller coordinates of both
(:mod:`~multilift.envs.models.compiled_coordinates`), and writes the observation, the
tracking errors, the reward terms and the crash, divergence and time-limit flags. A
single env and the batch call the same per-copy code (:func:`_step_copy`), so they are
bit-identical; the batch runs its copies in a numba ``prange`` or one after the other,
whichever is faster under the present load (:mod:`~multilift.envs.core.batch_threads`).
With ``compute_capacity_margin`` it also computes the capacity margin gamma of the true
state (:func:`~multilift.envs.models.wrench.system.packed_margin`, the wrench package's
compiled code), optionally observed and rewarded.

What needs Python stays in the env: the reference (trajectories are numpy), drawing the
noise from the env's seeded generator, and the ``info`` dict.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numba as nb
import numpy as np
from numpy.typing import NDArray

from multilift.envs.analytic import period as analytic_period
from multilift.envs.core import kernel_rows as kr
from multilift.envs.core.batch_threads import BatchScheduler
from multilift.envs.models.rotations import quat_to_rot, wrap_angle
from multilift.envs.models.wrench.system import pack_model, packed_margin
from multilift.envs.sim import mujoco_capi, onboard, readout
from multilift.envs.sim.builder import MUJOCO_FIDELITIES
from multilift.envs.sim.mujoco_capi import as_void_pointer

FloatArray = NDArray[np.float64]

#: The env's fidelities: MuJoCo's, and the taut-cable model of :mod:`multilift.envs.analytic`.
FIDELITIES = MUJOCO_FIDELITIES + ("analytic",)
#: Systems whose coordinates the kernel computes. The FPR's q = [p, eta, theta] is the
#: Fly-Crane's closed form with the hinge points as anchors and the radial directions as
#: the pairs' normals (an elevation above the platform plane).
SYSTEM_CODE = {"acts": 0, "flycrane": 1, "fpr": 1}


def has_thrust_axes(fidelity: str) -> bool:
    """Whether quadrotors of ``fidelity`` have an attitude (observed as thrust axes).

    ``rigid_body`` quadrotors have their body's; ``analytic`` ones the zero-yaw attitude of
    their thrust vector (the one the onboard loop would hold); ``ideal_thrust`` none.
    """
    return fidelity != "ideal_thrust"

#: Columns of the per-copy ``scalars`` output.
(S_POSITION_ERROR, S_ANGLE_ERROR, S_REWARD_ALIVE, S_REWARD_POSITION, S_REWARD_ANGLE,
 S_REWARD_EFFORT, S_REWARD, S_TOO_FAR, S_DIVERGED, S_QUAD_QUAD, S_QUAD_GROUND, S_LOAD_GROUND,
 S_CRASHED, S_TRUNCATED, S_ACTION_CLIPPED, S_SATURATED, S_REWARD_POSITION_COARSE,
 S_CAPACITY_MARGIN, S_REWARD_CAPACITY_MARGIN, S_SLACK) = range(20)
N_SCALARS = 20
#: Reward terms: their weights (``weights``) and kernel widths (``widths``), in order.
REWARD_TERMS = ("alive", "position", "position_coarse", "angle", "effort", "capacity_margin")
REWARD_WIDTHS = ("position_m", "position_coarse_m", "angle_rad", "effort", "capacity_margin_n")
#: Per-copy status: stepped; not stepped (non-finite action); singular coordinates.
STATUS_OK, STATUS_BAD_ACTION, STATUS_SINGULAR = 0, 1, 2
#: Columns of ``field_ptrs``: the MjData pointer, the arrays the kernel reads or writes,
#: MuJoCo's warning counters (``MjData.warning.number``), then the copy's own MjModel
#: (copies may differ in masses: domain randomisation).
FIELDS = ("qpos", "qvel", "ctrl", "sensordata", "actuator_force", "xmat")
_P_WARNINGS, _P_MODEL = len(FIELDS) + 1, len(FIELDS) + 2
_N_PTRS = len(FIELDS) + 3
#: Columns of ``noise`` (per body: n quadrotors, then the load): position and velocity
#: noise (uniform [0, 1) draws), rotation axis (normal draws), rotation angle ([0, 1)).
NOISE_WIDTH = 10

_JIT = {"cache": True, "error_model": "numpy"}


# Slots of the descriptor: the addresses of the kernel's arrays, then its constants.
_ARRAYS = ("field_ptrs", "sizes", "actions", "act_gain_up", "act_gain_down", "command", "bias",
           "params", "mixer_inv", "observer", "saturated", "adr", "quad_body", "quad_origin",
           "load_adr", "tension_adr", "meas_idx", "crash_adr", "noise", "noise_amplitude",
           "model_params", "angle_mask", "ref", "weights", "state", "meas", "coords", "obs",
           "scalars", "status", "consts", "act_trim", "widths", "obs_scale", "obs_low",
           "obs_high", "integral", "wrench_f", "wrench_i", "quad_sensors", "analytic_x",
           "analytic_p")
(D_FIELD_PTRS, D_SIZES, D_ACTIONS, D_ACT_GAIN_UP, D_ACT_GAIN_DOWN, D_COMMAND, D_BIAS, D_PARAMS,
 D_MIXER_INV, D_OBSERVER, D_SATURATED, D_ADR, D_QUAD_BODY, D_QUAD_ORIGIN, D_LOAD_ADR,
 D_TENSION_ADR, D_MEAS_IDX, D_CRASH_ADR, D_NOISE, D_NOISE_AMPLITUDE, D_MODEL_PARAMS,
 D_ANGLE_MASK, D_REF,
 D_WEIGHTS, D_STATE, D_MEAS, D_COORDS, D_OBS, D_SCALARS, D_STATUS,
 D_CONSTS, D_ACT_TRIM, D_WIDTHS, D_OBS_SCALE, D_OBS_LOW, D_OBS_HIGH,
 D_INTEGRAL, D_WRENCH_F, D_WRENCH_I, D_QUAD_SENSORS, D_ANALYTIC_X,
 D_ANALYTIC_P) = range(len(_ARRAYS))
_INTS = ("num", "n", "m", "k", "width", "level", "rigid", "ideal",
         "system", "row_size", "obs_size", "n_warnings", "warn_qpos", "warn_qvel", "warn_qacc",
         "margin", "n_wrench_f", "n_wrench_i", "obs_margin", "analytic", "axes", "x_size",
         "p_size")
(D_NUM, D_N, D_M, D_K, D_WIDTH, D_LEVEL, D_RIGID, D_IDEAL,
 D_SYSTEM, D_ROW_SIZE, D_OBS_SIZE, D_N_WARNINGS, D_WARN_QPOS, D_WARN_QVEL,
 D_WARN_QACC, D_MARGIN, D_N_WRENCH_F, D_N_WRENCH_I,
 D_OBS_MARGIN, D_ANALYTIC, D_AXES, D_X_SIZE,
 D_P_SIZE) = range(len(_ARRAYS), len(_ARRAYS) + len(_INTS))
#: Arrays that are not float64.
_DTYPES = {name: np.dtype(np.int64) for name in (
    "field_ptrs", "sizes", "adr", "quad_body", "load_adr", "tension_adr", "meas_idx",
    "crash_adr", "status", "wrench_i", "quad_sensors")}
_DTYPES.update(saturated=np.dtype(np.bool_), angle_mask=np.dtype(np.bool_),
               obs=np.dtype(np.float32))
#: The per-copy arrays (row e belongs to copy e): what a copy of an env carries over.
ROW_ARRAYS = ("actions", "command", "bias", "observer", "saturated", "noise", "ref", "state",
              "meas", "coords", "obs", "scalars", "status", "integral", "noise_amplitude",
              "analytic_x")
#: Entries of ``consts``: physics timestep (s), gravity (m/s^2), tracking-error limit (m),
#: episode duration (s), integral update rate dt/tau (0: no integral observation).
C_TIMESTEP, C_GRAVITY, C_MAX_ERROR, C_DURATION, C_INTEGRAL_RATE = range(5)
N_CONSTS = 5


@nb.njit(inline="always", **_JIT)
def _f64(desc: np.ndarray, slot: int, shape: tuple) -> np.ndarray:  # type: ignore[type-arg]
    return nb.carray(as_void_pointer(desc[slot]), shape, np.float64)


@nb.njit(inline="always", **_JIT)
def _i64(desc: np.ndarray, slot: int, shape: tuple) -> np.ndarray:  # type: ignore[type-arg]
    return nb.carray(as_void_pointer(desc[slot]), shape, np.int64)


@nb.njit(inline="always", **_JIT)
def _bool(desc: np.ndarray, slot: int, shape: tuple) -> np.ndarray:  # type: ignore[type-arg]
    return nb.carray(as_void_pointer(desc[slot]), shape, np.bool_)


@nb.njit(inline="always", **_JIT)
def _crash_contacts(sc: np.ndarray, sensordata: np.ndarray, crash_adr: np.ndarray,
                    n: int) -> None:
    """Quad-ground, quad-quad and load-ground flags from the crash sensors (contacts found)."""
    quad_ground, quad_quad = False, False
    for j in range(n):
        quad_ground = quad_ground or sensordata[crash_adr[j]] > 0
    for j in range(n, crash_adr.shape[0] - 1):
        quad_quad = quad_quad or sensordata[crash_adr[j]] > 0
    sc[S_QUAD_GROUND] = 1.0 if quad_ground else 0.0
    sc[S_QUAD_QUAD] = 1.0 if quad_quad else 0.0
    sc[S_LOAD_GROUND] = 1.0 if sensordata[crash_adr[-1]] > 0 else 0.0


@nb.njit(**_JIT)
def _score(sc: np.ndarray, ref: np.ndarray, q_true: np.ndarray, st: np.ndarray,
           angle_mask: np.ndarray, weights: np.ndarray, widths: np.ndarray, effort: float,
           n: int, m: int, max_error: float) -> None:
    """Write the true tracking errors, the shaping reward terms and the too-far flag.

    Each shaping term is its weight times a kernel in (0, 1] of an error: exp(-(e/w)^2)
    for the load position (m; a fine and a coarse width) and the coordinate angles (rad),
    exp(-(|a|^2/n)/w) for the effort. The alive term needs the crash flags: the caller
    adds it and zeroes the terms of a crashed step.
    """
    o_lp = readout.row_offsets(n, m)[readout.K_LOAD_POS]
    pos2, ang2 = 0.0, 0.0
    for j in range(angle_mask.shape[0]):
        err = ref[0, j] - q_true[j]
        if angle_mask[j]:
            ang2 += wrap_angle(err) ** 2
        elif j < 3:
            pos2 += err * err
    pos_err, ang_err = np.sqrt(pos2), np.sqrt(ang2)
    sc[S_POSITION_ERROR] = pos_err
    sc[S_ANGLE_ERROR] = ang_err
    sc[S_REWARD_POSITION] = weights[1] * np.exp(-pos2 / widths[0] ** 2)
    sc[S_REWARD_POSITION_COARSE] = weights[2] * np.exp(-pos2 / widths[1] ** 2)
    sc[S_REWARD_ANGLE] = weights[3] * np.exp(-ang2 / widths[2] ** 2)
    sc[S_REWARD_EFFORT] = weights[4] * np.exp(-effort / n / widths[3])
    far2 = 0.0
    for c in range(3):
        far2 += (st[o_lp + c] - ref[0, c]) ** 2
    sc[S_TOO_FAR] = 1.0 if far2 > max_error * max_error else 0.0


@nb.njit(inline="always", **_JIT)
def _instability_count(desc: np.ndarray, ptr: np.ndarray) -> int:
    """How often MuJoCo has flagged bad qpos, qvel or qacc in this MjData (its warnings)."""
    # MjWarningStat is {int lastinfo; int number}: the view starts at warning[0].number.
    number = nb.carray(as_void_pointer(ptr[_P_WARNINGS]), (2 * desc[D_N_WARNINGS],),
                       np.int32)
    return (number[2 * desc[D_WARN_QPOS]] + number[2 * desc[D_WARN_QVEL]]
            + number[2 * desc[D_WARN_QACC]])


@nb.njit(inline="always", **_JIT)
def _capacity_margin(desc: np.ndarray, st: np.ndarray, load_acc: np.ndarray, n: int,
                     m: int) -> float:
    """Capacity margin gamma (N) of a true state row at the load acceleration ``load_acc``.

    :func:`~multilift.envs.models.wrench.system.packed_margin` of the env's model (the
    computation of the numpy API); NaN where it needs the support-function method.
    """
    (_, o_qp, _, _, _, o_lp, _, o_lq, _, _, _, _) = readout.row_offsets(n, m)
    rot = np.empty((3, 3))
    quat_to_rot(st[o_lq], st[o_lq + 1], st[o_lq + 2], st[o_lq + 3], rot)
    return packed_margin(_f64(desc, D_WRENCH_F, (desc[D_N_WRENCH_F],)),
                         _i64(desc, D_WRENCH_I, (desc[D_N_WRENCH_I],)),
                         st[o_qp: o_qp + 3 * n].reshape((n, 3)), st[o_lp: o_lp + 3], rot,
                         load_acc)


@nb.njit(inline="always", **_JIT)
def _margin_outputs(desc: np.ndarray, sc: np.ndarray, ob: np.ndarray, st: np.ndarray,
                    load_acc: np.ndarray, n: int, m: int, obs_size: int, weight: float,
                    width: float) -> None:
    """Gamma, its reward term and (optionally) its observation entries (NaN, 0 when off).

    The reward term is ``weight (1 - exp(-gamma / width))`` for gamma > 0, else 0; the
    observation's optional last m + 1 entries are gamma (0 where it is NaN) and the true
    cable tensions, scaled and clipped like the others.
    """
    gamma = _capacity_margin(desc, st, load_acc, n, m) if desc[D_MARGIN] != 0 else np.nan
    sc[S_CAPACITY_MARGIN] = gamma
    sc[S_REWARD_CAPACITY_MARGIN] = 0.0
    if weight > 0.0 and gamma > 0.0:
        sc[S_REWARD_CAPACITY_MARGIN] = weight * (1.0 - np.exp(-gamma / width))
    if desc[D_OBS_MARGIN] != 0:
        o_t = readout.row_offsets(n, m)[readout.K_TENSION]
        scale, low = _f64(desc, D_OBS_SCALE, (obs_size,)), _f64(desc, D_OBS_LOW, (obs_size,))
        high = _f64(desc, D_OBS_HIGH, (obs_size,))
        for j in range(m + 1):
            o = obs_size - m - 1 + j
            value = (0.0 if np.isnan(gamma) else gamma) if j == 0 else st[o_t + j - 1]
            ob[o] = min(max(value * scale[o], low[o]), high[o])


@nb.njit(inline="always", **_JIT)
def _mujoco_period(e: int, desc: np.ndarray, n_substeps: int, st: np.ndarray,
                   me: np.ndarray, sc: np.ndarray) -> float:
    """MuJoCo backends: run copy e's period, read its state and measurement, set its flags.

    Divergence: a non-finite state, or MuJoCo found one during the period (it then warns
    and resets the data). Crash contacts: the scene's contact sensors. Returns the time.
    """
    num, n, m = desc[D_NUM], desc[D_N], desc[D_M]
    rigid = desc[D_RIGID] != 0
    ptr = _i64(desc, D_FIELD_PTRS, (num, _N_PTRS))[e]
    sizes = _i64(desc, D_SIZES, (6,))
    qpos = nb.carray(as_void_pointer(ptr[1]), (sizes[0],), np.float64)
    qvel = nb.carray(as_void_pointer(ptr[2]), (sizes[1],), np.float64)
    ctrl = nb.carray(as_void_pointer(ptr[3]), (sizes[2],), np.float64)
    sensordata = nb.carray(as_void_pointer(ptr[4]), (sizes[3],), np.float64)
    actuator_force = nb.carray(as_void_pointer(ptr[5]), (sizes[4],), np.float64)
    xmat = nb.carray(as_void_pointer(ptr[6]), (sizes[5],), np.float64)
    adr = _i64(desc, D_ADR, (n, 3))
    quad_sensors = _i64(desc, D_QUAD_SENSORS, (n, 4))
    consts = _f64(desc, D_CONSTS, (N_CONSTS,))
    unstable = _instability_count(desc, ptr)
    if n_substeps > 0:
        onboard.run_substeps(
            ptr[_P_MODEL], ptr[0], n_substeps, desc[D_LEVEL], rigid,
            _f64(desc, D_COMMAND, (num, n, desc[D_WIDTH]))[e],
            _f64(desc, D_BIAS, (num, n, 3))[e], _f64(desc, D_PARAMS, (n, onboard.N_PARAMS)),
            _f64(desc, D_MIXER_INV, (4, 4)), adr, qpos, qvel, ctrl,
            _f64(desc, D_OBSERVER, (num, n, 9))[e], consts[C_TIMESTEP], consts[C_GRAVITY],
            _bool(desc, D_SATURATED, (num, n))[e], sensordata, quad_sensors,
        )
    time = mujoco_capi.read_clock(ptr[_P_MODEL], ptr[0])
    readout.read_true_state(
        time, qpos, qvel, sensordata, actuator_force, xmat, rigid, adr,
        _i64(desc, D_QUAD_BODY, (n,)), _f64(desc, D_QUAD_ORIGIN, (n, 3)),
        _i64(desc, D_LOAD_ADR, (2,)), _i64(desc, D_TENSION_ADR, (m,)), st, quad_sensors,
    )
    if desc[D_IDEAL] == 0:
        readout.read_measured_state(time, sensordata, _i64(desc, D_MEAS_IDX, (n + 1, 13)), m,
                                    me)
    finite = True
    for j in range(qpos.shape[0]):
        finite = finite and np.isfinite(qpos[j])
    sc[S_DIVERGED] = 1.0 if not finite or _instability_count(desc, ptr) > unstable else 0.0
    _crash_contacts(sc, sensordata, _i64(desc, D_CRASH_ADR, (n + n * (n - 1) // 2 + 1,)), n)
    sc[S_SLACK] = 0.0  # a MuJoCo cable goes slack and flies on
    return time


@nb.njit(inline="always", **_JIT)
def _analytic_period(e: int, desc: np.ndarray, n_substeps: int, st: np.ndarray,
                     sc: np.ndarray) -> float:
    """Analytic backend: run copy e's period, read its state row, set its flags.

    Divergence: a non-finite state or a singular constraint solve. Slack: a tension
    below zero during the period. Crash contacts: by geometry. Returns the time.
    """
    num, n, m = desc[D_NUM], desc[D_N], desc[D_M]
    x = _f64(desc, D_ANALYTIC_X, (num, desc[D_X_SIZE]))[e]
    p = _f64(desc, D_ANALYTIC_P, (desc[D_P_SIZE],))
    consts = _f64(desc, D_CONSTS, (N_CONSTS,))
    ok, least = analytic_period.run_period(
        x, p, n, m, n_substeps, desc[D_LEVEL], _f64(desc, D_COMMAND, (num, n, 3))[e],
        _f64(desc, D_BIAS, (num, n, 3))[e], _f64(desc, D_PARAMS, (n, onboard.N_PARAMS)),
        _f64(desc, D_MIXER_INV, (4, 4)), _i64(desc, D_ADR, (n, 3)),
        _f64(desc, D_OBSERVER, (num, n, 9))[e], consts[C_TIMESTEP], consts[C_GRAVITY],
        _bool(desc, D_SATURATED, (num, n))[e])
    analytic_period.read_state(x, n, m, st)
    finite = ok
    for j in range(x.shape[0]):
        finite = finite and np.isfinite(x[j])
    sc[S_DIVERGED] = 0.0 if finite else 1.0
    sc[S_SLACK] = 1.0 if finite and least < 0.0 else 0.0
    quad_ground, quad_quad, load_ground = analytic_period.contact_flags(x, p, n, m)
    sc[S_QUAD_GROUND] = 1.0 if quad_ground else 0.0
    sc[S_QUAD_QUAD] = 1.0 if quad_quad else 0.0
    sc[S_LOAD_GROUND] = 1.0 if load_ground else 0.0
    return x[0]


@nb.njit(inline="always", **_JIT)
def _map_action(desc: np.ndarray, a: np.ndarray, command: np.ndarray,
                saturated: np.ndarray) -> None:
    """ActionMap.to_physical of the clipped action into ``command``; clear the flags."""
    n, width = desc[D_N], desc[D_WIDTH]
    trim = _f64(desc, D_ACT_TRIM, (n, width))
    up, down = _f64(desc, D_ACT_GAIN_UP, (n, width)), _f64(desc, D_ACT_GAIN_DOWN, (n, width))
    for i in range(n):
        for w in range(width):
            c = min(max(a[i * width + w], -1.0), 1.0)
            command[i, w] = trim[i, w] + (c * up[i, w] if c >= 0.0 else c * down[i, w])
        saturated[i] = False


@nb.njit(**_JIT)
def _step_copy(e: int, desc: np.ndarray, n_substeps: int) -> int:
    """One control period (``n_substeps`` physics steps) and post-step of copy e.

    The arrays and constants are those :class:`StepKernel` documents, found through the
    descriptor ``desc`` (their addresses). Returns the copy's status.
    """
    num, n, m, k = desc[D_NUM], desc[D_N], desc[D_M], desc[D_K]
    width, size, obs_size = desc[D_WIDTH], desc[D_ROW_SIZE], desc[D_OBS_SIZE]
    ideal, system = desc[D_IDEAL] != 0, desc[D_SYSTEM]
    consts = _f64(desc, D_CONSTS, (N_CONSTS,))
    saturated = _bool(desc, D_SATURATED, (num, n))[e]
    status = _i64(desc, D_STATUS, (num,))
    a = _f64(desc, D_ACTIONS, (num, n * width))[e]
    finite, clipped, effort = kr.action_effort(a)
    if not finite:
        status[e] = STATUS_BAD_ACTION
        return STATUS_BAD_ACTION
    if n_substeps > 0:
        _map_action(desc, a, _f64(desc, D_COMMAND, (num, n, width))[e], saturated)
    st = _f64(desc, D_STATE, (num, size))[e]
    me = _f64(desc, D_MEAS, (num, size))[e]
    sc = _f64(desc, D_SCALARS, (num, N_SCALARS))[e]
    analytic = desc[D_ANALYTIC] != 0
    if analytic:
        time = _analytic_period(e, desc, n_substeps, st, sc)
    else:
        time = _mujoco_period(e, desc, n_substeps, st, me, sc)
    if ideal or analytic:  # the measurement is the true state (plus noise)
        measured = readout.row_offsets(n, m)[readout.K_TENSION]  # end of the measured keys
        for j in range(measured):
            me[j] = st[j]
        for j in range(measured, size):
            me[j] = 0.0
    if not ideal:
        kr.add_noise(me, _f64(desc, D_NOISE, (num, n + 1, NOISE_WIDTH))[e],
                     _f64(desc, D_NOISE_AMPLITUDE, (num, 3))[e], n, m)
    coords = _f64(desc, D_COORDS, (num, 4, k))[e]
    model_params = _f64(desc, D_MODEL_PARAMS, (6, 3))
    q_meas, qd_meas, q_true = coords[0], coords[1], coords[2]
    ok = kr.row_coordinates(system, me, n, m, model_params, q_meas, qd_meas)
    if ideal:
        for j in range(k):
            q_true[j] = q_meas[j]
            coords[3, j] = qd_meas[j]
    else:
        ok = kr.row_coordinates(system, st, n, m, model_params, q_true, coords[3]) and ok
    ob = nb.carray(as_void_pointer(desc[D_OBS]), (num, obs_size), np.float32)[e]
    r = _f64(desc, D_REF, (num, 3, k))[e]
    angle_mask = _bool(desc, D_ANGLE_MASK, (k,))
    integral = _f64(desc, D_INTEGRAL, (num, 3))[e]
    rate = consts[C_INTEGRAL_RATE]
    for c in range(3):  # low-passed measured load position error (a leaky integral)
        integral[c] = 0.0 if n_substeps == 0 else integral[c] + rate * (
            r[0, c] - q_meas[c] - integral[c])
    kr.observe(ob, r, q_meas, qd_meas, me, angle_mask, n, m, desc[D_AXES] != 0, integral,
               rate > 0.0, _f64(desc, D_OBS_SCALE, (obs_size,)),
               _f64(desc, D_OBS_LOW, (obs_size,)), _f64(desc, D_OBS_HIGH, (obs_size,)))
    weights = _f64(desc, D_WEIGHTS, (len(REWARD_TERMS),))
    widths_m = _f64(desc, D_WIDTHS, (len(REWARD_WIDTHS),))
    _margin_outputs(desc, sc, ob, st, r[2, :3], n, m, obs_size, weights[5], widths_m[4])
    _score(sc, r, q_true, st, angle_mask, weights, widths_m, effort, n, m, consts[C_MAX_ERROR])
    crashed = (sc[S_DIVERGED] > 0 or sc[S_TOO_FAR] > 0 or sc[S_QUAD_QUAD] > 0
               or sc[S_QUAD_GROUND] > 0 or sc[S_LOAD_GROUND] > 0 or sc[S_SLACK] > 0)
    sc[S_CRASHED] = 1.0 if crashed else 0.0
    if crashed:  # a crashed step earns nothing: staying in flight always pays more
        for j in (S_REWARD_POSITION, S_REWARD_POSITION_COARSE, S_REWARD_ANGLE, S_REWARD_EFFORT,
                  S_REWARD_CAPACITY_MARGIN):
            sc[j] = 0.0
    sc[S_REWARD_ALIVE] = 0.0 if crashed else weights[0]
    sc[S_REWARD] = (sc[S_REWARD_ALIVE] + sc[S_REWARD_POSITION] + sc[S_REWARD_POSITION_COARSE]
                    + sc[S_REWARD_ANGLE] + sc[S_REWARD_EFFORT]) + sc[S_REWARD_CAPACITY_MARGIN]
    sc[S_TRUNCATED] = 1.0 if not crashed and time >= consts[C_DURATION] - 1e-9 else 0.0
    sc[S_ACTION_CLIPPED] = 1.0 if clipped else 0.0
    any_sat = False
    for i in range(n):
        any_sat = any_sat or saturated[i]
    sc[S_SATURATED] = 1.0 if any_sat else 0.0
    status[e] = STATUS_OK if ok else STATUS_SINGULAR
    return status[e]


@nb.njit(**_JIT)
def step_copies(rows: np.ndarray, desc: np.ndarray, n_substeps: int) -> int:
    """Step the copies ``rows`` one after the other; returns the largest status."""
    worst = 0
    for r in range(rows.shape[0]):
        worst = max(worst, _step_copy(rows[r], desc, n_substeps))
    return worst


@nb.njit(parallel=True, **_JIT)
def step_copies_parallel(rows: np.ndarray, desc: np.ndarray, n_substeps: int) -> int:
    """:func:`step_copies` with the copies in parallel threads (each copy in one thread)."""
    for r in nb.prange(rows.shape[0]):
        _step_copy(rows[r], desc, n_substeps)
    status = _i64(desc, D_STATUS, (desc[D_NUM],))
    worst = 0
    for r in range(rows.shape[0]):
        worst = max(worst, status[rows[r]])
    return worst


class StepKernel:
    """The arrays of N copies of one system env and the compiled call that steps them.

    A single env owns one with N = 1; the batched env builds one over its N copies and
    points each copy's simulation arrays and rows at it, so every copy's
    ``measurement()``, ``reference()`` and coordinates stay current. Copy e's inputs are
    row e of :attr:`actions`, :attr:`ref` (the reference at the end of the period:
    position, velocity, acceleration, (3, k)) and :attr:`noise`; its outputs row e of
    :attr:`state` and :attr:`meas` (rows of
    :mod:`~multilift.envs.sim.readout`), :attr:`coords` (q_meas, qd_meas, q_true,
    qd_true), :attr:`obs`, :attr:`scalars` (the ``S_*`` columns) and :attr:`status`.
    The compiled call finds every array through :attr:`desc` (their addresses): write
    into them in place, never rebind them.

    Args:
        envs: The copies (:class:`~multilift.envs.core.base_env.CableTeamEnv`, one system and
            one set of constructor arguments).
    """

    def __init__(self, envs: list[Any]) -> None:
        first = envs[0]
        sims = [env.sim for env in envs]
        s0, lay = sims[0], sims[0].layout
        self.num = num = len(envs)
        self.n, self.m, k = s0.n, s0.m, first.angle_mask.size
        #: The analytic backend (a state vector per copy) or MuJoCo (an MjData per copy).
        self.analytic = analytic = first.fidelity == "analytic"
        if analytic:
            self.field_ptrs = np.zeros((num, _N_PTRS), dtype=np.int64)
            self.sizes = np.zeros(6, dtype=np.int64)
            self.analytic_x = np.zeros((num, s0.x.size))
            for e, sim in enumerate(sims):  # the simulations' state vectors become rows
                self.analytic_x[e] = sim.x
                sim.x = self.analytic_x[e]
            self.analytic_p = np.ascontiguousarray(s0.constants, dtype=float)
        else:
            if s0.data.warning.number.strides != (8,):
                raise RuntimeError("unexpected MjWarningStat layout in this MuJoCo version")
            self.field_ptrs = np.array(
                [[sim.data._address] + [getattr(sim.data, f).ctypes.data for f in FIELDS]
                 + [sim.data.warning.number.ctypes.data, sim.model._address] for sim in sims],
                dtype=np.int64)
            self.sizes = np.array([getattr(s0.data, f).size for f in FIELDS], dtype=np.int64)
            self.analytic_x, self.analytic_p = np.zeros((num, 1)), np.zeros(1)
        self.command = np.zeros((num,) + s0._command.shape)
        self.bias = np.zeros((num, self.n, 3))
        self.observer = np.zeros((num, self.n, 9))
        self.saturated = np.zeros((num, self.n), dtype=np.bool_)
        for e, sim in enumerate(sims):  # the simulations now write into these rows
            self.command[e], self.observer[e] = sim._command, sim._observer
            self.bias[e], self.saturated[e] = sim.bias_force, sim.saturated
            sim._command, sim.bias_force = self.command[e], self.bias[e]
            sim._observer, sim.saturated = self.observer[e], self.saturated[e]
        amap = first.action_map
        self.act_trim = np.ascontiguousarray(amap.trim, dtype=float)
        self.act_gain_up, self.act_gain_down = amap.gain_up.copy(), amap.gain_down.copy()
        self.params, self.mixer_inv = s0._params, s0._mixer_inv
        self.adr, self.quad_body, self.quad_origin = lay.adr, lay.quad_body, lay.quad_origin
        self.load_adr, self.tension_adr = lay.load_adr, lay.tension_adr
        self.meas_idx, self.crash_adr = lay.meas_idx, lay.crash_adr
        self.quad_sensors = lay.quad_sensors
        meas_cfg = first.scenario.measurement
        self.ideal = first.ideal_sensing
        self.noise = np.zeros((num, self.n + 1, NOISE_WIDTH))
        self.noise_amplitude = np.tile([meas_cfg.position_noise_m, meas_cfg.velocity_noise_m_s,
                                        np.deg2rad(meas_cfg.angle_noise_deg)], (num, 1))
        self.model_params = np.ascontiguousarray(first.kernel_model_params(), dtype=float)
        self.angle_mask = np.asarray(first.angle_mask, dtype=np.bool_).copy()
        w, widths = first.reward_weights, first.reward_widths
        self.weights = np.array([w[key] for key in REWARD_TERMS])
        self.widths = np.array([widths[key] for key in REWARD_WIDTHS])
        self.obs_scale, self.obs_low, self.obs_high = first.observation_scaling()
        self.integral = np.zeros((num, 3))
        # The capacity margin: the true model's constants for the compiled wrench code.
        self.margin = bool(first.compute_capacity_margin)
        self.obs_margin = bool(getattr(first, "observe_capacity_margin", False))
        self.wrench_f, self.wrench_i = (pack_model(first.truth) if self.margin else
                                        (np.zeros(1), np.zeros(1, dtype=np.int64)))
        self.ref = np.zeros((num, 3, k))
        self.actions = np.zeros((num, amap.size))
        self.state = np.zeros((num, lay.row_size))
        self.meas = np.zeros((num, lay.row_size))
        self.coords = np.zeros((num, 4, k))
        self.obs = np.zeros((num,) + first.observation_space.shape, dtype=np.float32)
        self.scalars = np.zeros((num, N_SCALARS))
        self.status = np.zeros(num, dtype=np.int64)
        tau = first.integral_time_constant_s
        self.consts = np.array([s0.timestep, first.config.physics.gravity,
                                first.max_tracking_error, first.scenario.task.duration_s,
                                0.0 if tau is None else min(1.0, s0.dt / tau)])
        self.n_substeps = s0.n_substeps
        #: Serial or threaded stepping of the batch (:mod:`~multilift.envs.core.batch_threads`).
        self.scheduler = BatchScheduler()
        self.all_rows = np.arange(num, dtype=np.int64)
        arrays = [getattr(self, name) for name in _ARRAYS]
        for name, arr in zip(_ARRAYS, arrays, strict=True):
            dtype = _DTYPES.get(name, np.float64)
            if arr.dtype != dtype or not arr.flags.c_contiguous:
                raise TypeError(f"step kernel array {name} must be C-contiguous {dtype}, got "
                                f"{arr.dtype}")
        ints = {"num": num, "n": self.n, "m": self.m, "k": k,
                "width": self.command.shape[2], "level": s0._level_code,
                "rigid": int(lay.rigid), "ideal": int(self.ideal),
                "system": SYSTEM_CODE[first.system], "row_size": lay.row_size,
                "obs_size": self.obs.shape[1],
                "n_warnings": 0 if analytic else len(s0.data.warning),
                "warn_qpos": int(mujoco.mjtWarning.mjWARN_BADQPOS),
                "warn_qvel": int(mujoco.mjtWarning.mjWARN_BADQVEL),
                "warn_qacc": int(mujoco.mjtWarning.mjWARN_BADQACC),
                "margin": int(self.margin), "n_wrench_f": self.wrench_f.size,
                "n_wrench_i": self.wrench_i.size, "obs_margin": int(self.obs_margin),
                "analytic": int(analytic), "axes": int(has_thrust_axes(first.fidelity)),
                "x_size": self.analytic_x.shape[1], "p_size": self.analytic_p.size}
        self._arrays = arrays  # the descriptor holds their addresses: keep them alive
        self.desc = np.array([arr.ctypes.data for arr in arrays] + [ints[k] for k in _INTS],
                             dtype=np.int64)
        # What the addresses and constants came from, checked by run(): each copy's
        # simulation, its MjModel, MjData (also kept alive: the kernel points into it) and
        # a live view of its options; and the timestep the kernel's constants hold.
        self._bound = [] if analytic else [(sim, sim.model, sim.data, sim.model.opt)
                                           for sim in sims]
        self._timestep = float(s0.timestep)

    def __reduce__(self) -> Any:
        """Refuse to be copied or pickled: a copy would step the original's memory."""
        raise TypeError("a StepKernel holds raw addresses of its envs' MjData and arrays; "
                        "copy or pickle the env instead (it rebuilds its kernel)")

    def _raise_unbound(self, sim: Any, model: Any, data: Any, opt: Any) -> None:
        """Say how a copy's simulation left what the kernel was built over."""
        fix = "build a new env (make it with the wanted arguments) instead"
        if sim.data is not data:
            raise RuntimeError(
                "env.unwrapped.sim.data was rebound to another MjData after the env was built; "
                "the compiled step would still step the old one. Copy a state into the env's "
                f"own MjData (mujoco.mj_copyData(sim.data, sim.model, other)), or {fix}")
        if sim.model is not model:
            raise RuntimeError(
                "env.unwrapped.sim.model was rebound to another MjModel after the env was "
                f"built; the compiled step would still step the old one: {fix}")
        raise RuntimeError(
            f"env.unwrapped.model.opt.timestep changed from {self._timestep} to {opt.timestep} "
            "s after the env was built; the compiled step's onboard loops, the control period "
            "and the reference clock use the old one. Set the physics rate in the system "
            f"config (physics.rate_hz) and {fix}")

    def run(self, rows: np.ndarray, n_substeps: int | None = None) -> int:
        """Step copies ``rows`` one control period and return the largest status.

        ``n_substeps`` overrides the period's physics steps; 0 only reads the state and
        computes the outputs (at reset).

        Raises:
            RuntimeError: A copy's ``sim.data`` or ``sim.model`` was rebound, or its
                ``model.opt.timestep`` changed, since the kernel was built.
        """
        steps = self.n_substeps if n_substeps is None else n_substeps
        bound = (self._bound if rows.shape[0] == self.num or self.analytic else
                 [self._bound[e] for e in rows.tolist()])
        for sim, model, data, opt in bound:  # ~0.1 us a copy; 0.3-0.4 us for one env
            if sim.data is not data or sim.model is not model or opt.timestep != self._timestep:
                self._raise_unbound(sim, model, data, opt)
        if rows.shape[0] > 1:
            return self.scheduler.run(step_copies, step_copies_parallel, rows, self.desc, steps)
        return int(step_copies(rows, self.desc, steps))
