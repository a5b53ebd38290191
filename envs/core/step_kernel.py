"""One compiled call per env step: action map, the period, scores, and the batch driver.

For each copy of a system (one for a single env, N for the batched fast path) the
kernel clips and maps the normalised action to a physical command
(:class:`~multilift.envs.core.action_map.ActionMap`'s affine map), runs the control period
of its backend (:mod:`~multilift.envs.core.period_mujoco`: onboard loops and ``mj_step``;
:mod:`~multilift.envs.core.period_analytic`: the taut-cable model, with the slack flag),
which reads the true state and the measurement into rows
(:mod:`~multilift.envs.flight.state_row`), adds the measurement noise drawn by the env,
computes the controller coordinates of both
(:mod:`~multilift.envs.models.compiled_coordinates`), and writes the observation
(:mod:`~multilift.envs.core.kernel_rows`), the tracking errors, the reward terms
(:mod:`~multilift.envs.core.kernel_scores`) and the crash, divergence and time-limit
flags. A single env and the batch call the same per-copy code (:func:`_step_copy`), so
they are bit-identical; the batch runs its copies in a numba ``prange`` or one after the
other, whichever is faster under the present load
(:mod:`~multilift.envs.core.batch_threads`). With ``compute_capacity_margin`` it also
computes the capacity margin gamma of the true state, optionally observed and rewarded.
Each backend and margin setting is its own compiled variant (:func:`step_drivers`),
compiled at its first use: an env compiles neither the other backend's period nor the
margin's wrench code unless it runs them.
:class:`StepKernel` owns the arrays and the descriptor that points the compiled code at
them (:mod:`~multilift.envs.core.kernel_layout`).

What needs Python stays in the env: the reference (trajectories are numpy), drawing the
noise from the env's seeded generator, and the ``info`` dict.
"""

from __future__ import annotations

import functools
from typing import Any

import mujoco
import numba as nb
import numpy as np
from numpy.typing import NDArray

from multilift.envs.core import kernel_rows as kr
from multilift.envs.core.batch_threads import BatchScheduler, StepFn
from multilift.envs.core.kernel_layout import (
    ARRAYS,
    C_DURATION,
    C_INTEGRAL_RATE,
    C_MAX_ERROR,
    D_ACT_GAIN_DOWN,
    D_ACT_GAIN_UP,
    D_ACT_TRIM,
    D_ACTIONS,
    D_ANGLE_MASK,
    D_AXES,
    D_COMMAND,
    D_CONSTS,
    D_COORDS,
    D_IDEAL,
    D_INTEGRAL,
    D_K,
    D_M,
    D_MEAS,
    D_MODEL_PARAMS,
    D_N,
    D_NOISE,
    D_NOISE_AMPLITUDE,
    D_NUM,
    D_OBS,
    D_OBS_HIGH,
    D_OBS_LOW,
    D_OBS_SCALE,
    D_OBS_SIZE,
    D_REF,
    D_ROW_SIZE,
    D_SATURATED,
    D_SCALARS,
    D_STATE,
    D_STATUS,
    D_SYSTEM,
    D_WEIGHTS,
    D_WIDTH,
    D_WIDTHS,
    FIELDS,
    JIT,
    N_CONSTS,
    N_PTRS,
    N_SCALARS,
    NOISE_WIDTH,
    REWARD_TERMS,
    REWARD_WIDTHS,
    S_ACTION_CLIPPED,
    S_CRASHED,
    S_DIVERGED,
    S_LOAD_GROUND,
    S_QUAD_GROUND,
    S_QUAD_QUAD,
    S_REWARD,
    S_REWARD_ALIVE,
    S_REWARD_ANGLE,
    S_REWARD_ANGLE_COARSE,
    S_REWARD_CAPACITY_MARGIN,
    S_REWARD_EFFORT,
    S_REWARD_POSITION,
    S_REWARD_POSITION_COARSE,
    S_SATURATED,
    S_SLACK,
    S_TOO_FAR,
    S_TRUNCATED,
    STATUS_BAD_ACTION,
    STATUS_OK,
    STATUS_SINGULAR,
    bools,
    descriptor,
    f64,
    i64,
    model_param_rows,
)
from multilift.envs.core.kernel_scores import capacity_margin, margin_outputs, score
from multilift.envs.core.period_analytic import run_analytic_period
from multilift.envs.core.period_mujoco import run_mujoco_period
from multilift.envs.flight.state_row import K_TENSION, row_offsets
from multilift.envs.models.wrench.system import pack_model
from multilift.envs.sim.builder import MUJOCO_FIDELITIES
from multilift.envs.sim.mujoco_capi import as_void_pointer

FloatArray = NDArray[np.float64]

#: The env's fidelities: MuJoCo's, and the taut-cable model of :mod:`multilift.envs.analytic`.
FIDELITIES = MUJOCO_FIDELITIES + ("analytic",)
def has_thrust_axes(fidelity: str) -> bool:
    """Whether quadrotors of ``fidelity`` have an attitude (observed as thrust axes).

    ``rigid_body`` quadrotors have their body's; ``analytic`` ones the zero-yaw attitude of
    their thrust vector (the one the onboard loop would hold); ``ideal_thrust`` none.
    """
    return fidelity != "ideal_thrust"


@nb.njit(inline="always", **JIT)
def _map_action(desc: np.ndarray, a: np.ndarray, command: np.ndarray,
                saturated: np.ndarray) -> None:
    """ActionMap.to_physical of the clipped action into ``command``; clear the flags."""
    n, width = desc[D_N], desc[D_WIDTH]
    trim = f64(desc, D_ACT_TRIM, (n, width))
    up, down = f64(desc, D_ACT_GAIN_UP, (n, width)), f64(desc, D_ACT_GAIN_DOWN, (n, width))
    for i in range(n):
        for w in range(width):
            c = min(max(a[i * width + w], -1.0), 1.0)
            command[i, w] = trim[i, w] + (c * up[i, w] if c >= 0.0 else c * down[i, w])
        saturated[i] = False


@nb.njit(inline="always", **JIT)
def _step_copy(e: int, desc: np.ndarray, n_substeps: int, analytic: bool, margin: bool) -> int:
    """One control period (``n_substeps`` physics steps) and post-step of copy e.

    The arrays and constants are those :class:`StepKernel` documents, found through the
    descriptor ``desc`` (their addresses). ``analytic`` (the taut-cable backend, else
    MuJoCo's) and ``margin`` (compute the capacity margin) are compile-time constants of
    the driver it is inlined into (:func:`step_drivers`): numba prunes the branches they
    rule out before typing, so a driver compiles only the backend and analyses it runs.
    Returns the copy's status.
    """
    num, n, m, k = desc[D_NUM], desc[D_N], desc[D_M], desc[D_K]
    width, size, obs_size = desc[D_WIDTH], desc[D_ROW_SIZE], desc[D_OBS_SIZE]
    ideal, system = desc[D_IDEAL] != 0, desc[D_SYSTEM]
    consts = f64(desc, D_CONSTS, (N_CONSTS,))
    saturated = bools(desc, D_SATURATED, (num, n))[e]
    status = i64(desc, D_STATUS, (num,))
    a = f64(desc, D_ACTIONS, (num, n * width))[e]
    finite, clipped, effort = kr.action_effort(a)
    if not finite:
        status[e] = STATUS_BAD_ACTION
        return STATUS_BAD_ACTION
    if n_substeps > 0:
        _map_action(desc, a, f64(desc, D_COMMAND, (num, n, width))[e], saturated)
    st = f64(desc, D_STATE, (num, size))[e]
    me = f64(desc, D_MEAS, (num, size))[e]
    sc = f64(desc, D_SCALARS, (num, N_SCALARS))[e]
    if analytic:
        time = run_analytic_period(e, desc, n_substeps, st, sc)
    else:
        time = run_mujoco_period(e, desc, n_substeps, st, me, sc)
    if ideal or analytic:  # the measurement is the true state (plus noise)
        measured = row_offsets(n, m)[K_TENSION]  # end of the measured keys
        for j in range(measured):
            me[j] = st[j]
        for j in range(measured, size):
            me[j] = 0.0
    if not ideal:
        kr.add_noise(me, f64(desc, D_NOISE, (num, n + 1, NOISE_WIDTH))[e],
                     f64(desc, D_NOISE_AMPLITUDE, (num, 3))[e], n, m)
    coords = f64(desc, D_COORDS, (num, 4, k))[e]
    model_params = f64(desc, D_MODEL_PARAMS, (model_param_rows(n), 3))
    q_meas, qd_meas, q_true = coords[0], coords[1], coords[2]
    ok = kr.row_coordinates(system, me, n, m, model_params, q_meas, qd_meas)
    if ideal:
        for j in range(k):
            q_true[j] = q_meas[j]
            coords[3, j] = qd_meas[j]
    else:
        ok = kr.row_coordinates(system, st, n, m, model_params, q_true, coords[3]) and ok
    ob = nb.carray(as_void_pointer(desc[D_OBS]), (num, obs_size), np.float32)[e]
    r = f64(desc, D_REF, (num, 3, k))[e]
    angle_mask = bools(desc, D_ANGLE_MASK, (k,))
    integral = f64(desc, D_INTEGRAL, (num, 3))[e]
    rate = consts[C_INTEGRAL_RATE]
    for c in range(3):  # low-passed measured load position error (a leaky integral)
        integral[c] = 0.0 if n_substeps == 0 else integral[c] + rate * (
            r[0, c] - q_meas[c] - integral[c])
    kr.observe(ob, r, q_meas, qd_meas, me, angle_mask, n, m, desc[D_AXES] != 0, integral,
               rate > 0.0, f64(desc, D_OBS_SCALE, (obs_size,)),
               f64(desc, D_OBS_LOW, (obs_size,)), f64(desc, D_OBS_HIGH, (obs_size,)))
    weights = f64(desc, D_WEIGHTS, (len(REWARD_TERMS),))
    widths_m = f64(desc, D_WIDTHS, (len(REWARD_WIDTHS),))
    gamma = np.nan
    if margin:
        gamma = capacity_margin(desc, st, r[2, :3], n, m)
    margin_outputs(desc, sc, ob, st, gamma, n, m, obs_size, weights[5], widths_m[4])
    score(sc, r, q_true, st, angle_mask, weights, widths_m, effort, n, m, consts[C_MAX_ERROR])
    crashed = (sc[S_DIVERGED] > 0 or sc[S_TOO_FAR] > 0 or sc[S_QUAD_QUAD] > 0
               or sc[S_QUAD_GROUND] > 0 or sc[S_LOAD_GROUND] > 0 or sc[S_SLACK] > 0)
    sc[S_CRASHED] = 1.0 if crashed else 0.0
    if crashed:  # a crashed step earns nothing: staying in flight always pays more
        for j in (S_REWARD_POSITION, S_REWARD_POSITION_COARSE, S_REWARD_ANGLE,
                  S_REWARD_ANGLE_COARSE, S_REWARD_EFFORT, S_REWARD_CAPACITY_MARGIN):
            sc[j] = 0.0
    sc[S_REWARD_ALIVE] = 0.0 if crashed else weights[0]
    sc[S_REWARD] = (sc[S_REWARD_ALIVE] + sc[S_REWARD_POSITION] + sc[S_REWARD_POSITION_COARSE]
                    + sc[S_REWARD_ANGLE] + sc[S_REWARD_ANGLE_COARSE] + sc[S_REWARD_EFFORT]
                    ) + sc[S_REWARD_CAPACITY_MARGIN]
    sc[S_TRUNCATED] = 1.0 if not crashed and time >= consts[C_DURATION] - 1e-9 else 0.0
    sc[S_ACTION_CLIPPED] = 1.0 if clipped else 0.0
    any_sat = False
    for i in range(n):
        any_sat = any_sat or saturated[i]
    sc[S_SATURATED] = 1.0 if any_sat else 0.0
    status[e] = STATUS_OK if ok else STATUS_SINGULAR
    return status[e]


@functools.cache
def step_drivers(analytic: bool, margin: bool) -> tuple[StepFn, StepFn]:
    """The serial and the threaded step of copies of one variant, compiled at first use.

    ``analytic``: the taut-cable backend, else MuJoCo's; ``margin``: the capacity margin
    computed. Each variant is its own pair of compiled functions (numba caches them on
    disk keyed by these flags), so an env compiles neither the backend nor the analyses it
    does not use (at its defaults an ACTS needs neither the analytic period nor the margin).

    Returns:
        ``step_copies(rows, desc, n_substeps)``: the copies ``rows`` one after the other;
        ``step_copies_parallel``, the same in parallel threads (each copy in one thread).
        Both return the largest status.
    """

    @nb.njit(**JIT)
    def step_copies(rows: np.ndarray, desc: np.ndarray, n_substeps: int) -> int:
        worst = 0
        for r in range(rows.shape[0]):
            worst = max(worst, _step_copy(rows[r], desc, n_substeps, analytic, margin))
        return worst

    @nb.njit(parallel=True, **JIT)
    def step_copies_parallel(rows: np.ndarray, desc: np.ndarray, n_substeps: int) -> int:
        for r in nb.prange(rows.shape[0]):
            _step_copy(rows[r], desc, n_substeps, analytic, margin)
        status = i64(desc, D_STATUS, (desc[D_NUM],))
        worst = 0
        for r in range(rows.shape[0]):
            worst = max(worst, status[rows[r]])
        return worst

    return step_copies, step_copies_parallel


class StepKernel:
    """The arrays of N copies of one system env and the compiled call that steps them.

    A single env owns one with N = 1; the batched env builds one over its N copies. Each
    copy's simulation holds its rows of the arrays it shares (its ``kernel_rows()``,
    handed over by its ``bind_kernel_rows``) and each env reads its rows, so every copy's
    ``measurement()``, ``reference()`` and coordinates stay current. Copy e's inputs are
    row e of :attr:`actions`, :attr:`ref` (the reference at the end of the period:
    position, velocity, acceleration, (3, k)) and :attr:`noise`; its outputs row e of
    :attr:`state` and :attr:`meas` (rows of
    :mod:`~multilift.envs.flight.state_row`), :attr:`coords` (q_meas, qd_meas, q_true,
    qd_true), :attr:`obs`, :attr:`scalars` (the ``S_*`` columns) and :attr:`status`.
    The compiled call finds every array through :attr:`desc` (their addresses): write
    into them in place, never rebind them.

    Args:
        envs: The copies (:class:`~multilift.envs.core.base_env.TeamEnv`, one system and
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
            self.field_ptrs = np.zeros((num, N_PTRS), dtype=np.int64)
            self.sizes = np.zeros(6, dtype=np.int64)
            self.analytic_p = np.ascontiguousarray(s0.constants, dtype=float)
        else:
            if s0.data.warning.number.strides != (8,):
                raise RuntimeError("unexpected MjWarningStat layout in this MuJoCo version")
            self.field_ptrs = np.array(
                [[sim.data._address] + [getattr(sim.data, f).ctypes.data for f in FIELDS]
                 + [sim.data.warning.number.ctypes.data, sim.model._address] for sim in sims],
                dtype=np.int64)
            self.sizes = np.array([getattr(s0.data, f).size for f in FIELDS], dtype=np.int64)
            self.analytic_p = np.zeros(1)
        # The per-copy arrays the simulations hold (kernel_rows) get one row per copy here;
        # each simulation then holds its row (bind_kernel_rows), values kept.
        held = s0.kernel_rows()

        def rows_of(name: str) -> np.ndarray:
            return np.zeros((num,) + held[name].shape, dtype=held[name].dtype)

        self.command, self.bias = rows_of("command"), rows_of("bias")
        self.observer, self.saturated = rows_of("observer"), rows_of("saturated")
        self.analytic_x = rows_of("analytic_x") if analytic else np.zeros((num, 1))
        for e, sim in enumerate(sims):
            sim.bind_kernel_rows({name: getattr(self, name)[e] for name in held})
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
        if self.model_params.shape != (model_param_rows(self.n), 3):
            raise ValueError(f"kernel_model_params() must be ({model_param_rows(self.n)}, 3), "
                             f"got {self.model_params.shape}")
        self.angle_mask = np.asarray(first.angle_mask, dtype=np.bool_).copy()
        w, widths = first.reward_weights, first.reward_widths
        self.weights = np.array([w[key] for key in REWARD_TERMS])
        self.widths = np.array([widths[key] for key in REWARD_WIDTHS])
        self.obs_scale, self.obs_low, self.obs_high = first.observation_scaling()
        self.integral = np.zeros((num, 3))
        # The capacity margin: the true model's constants for the compiled wrench code.
        self.margin = bool(first.compute_capacity_margin)
        self.obs_margin = bool(getattr(first, "observe_capacity_margin", False))
        self.wrench_f: np.ndarray
        self.wrench_i: np.ndarray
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
                                first.task.max_tracking_error_m, first.task.duration_s,
                                0.0 if tau is None else min(1.0, s0.dt / tau)])
        self.n_substeps = s0.n_substeps
        #: Serial or threaded stepping of the batch (:mod:`~multilift.envs.core.batch_threads`).
        self.scheduler = BatchScheduler()
        self.all_rows = np.arange(num, dtype=np.int64)
        #: The compiled steps of this backend and margin setting (:func:`step_drivers`).
        self.drivers = step_drivers(analytic, self.margin)
        arrays = {name: getattr(self, name) for name in ARRAYS}
        ints = {"num": num, "n": self.n, "m": self.m, "k": k,
                "width": self.command.shape[2], "level": s0._level_code,
                "rigid": int(lay.rigid), "ideal": int(self.ideal),
                "system": first.system_spec.coordinate_code(first.coordinate_system),
                "row_size": lay.row_size, "obs_size": self.obs.shape[1],
                "n_warnings": 0 if analytic else len(s0.data.warning),
                "warn_qpos": int(mujoco.mjtWarning.mjWARN_BADQPOS),
                "warn_qvel": int(mujoco.mjtWarning.mjWARN_BADQVEL),
                "warn_qacc": int(mujoco.mjtWarning.mjWARN_BADQACC),
                "n_wrench_f": self.wrench_f.size, "n_wrench_i": self.wrench_i.size,
                "obs_margin": int(self.obs_margin), "axes": int(has_thrust_axes(first.fidelity)),
                "x_size": self.analytic_x.shape[1], "p_size": self.analytic_p.size}
        self._arrays = arrays  # the descriptor holds their addresses: keep them alive
        #: The descriptor (:func:`~multilift.envs.core.kernel_layout.descriptor`).
        self.desc = descriptor(arrays, ints)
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
        serial, parallel = self.drivers
        if rows.shape[0] > 1:
            return self.scheduler.run(serial, parallel, rows, self.desc, steps)
        return int(serial(rows, self.desc, steps))
