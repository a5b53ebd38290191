"""The step kernel's descriptor: where its arrays live and what its columns mean.

The compiled step (:mod:`~multilift.envs.core.step_kernel`) finds every array of its N
copies through one int64 descriptor ``desc``: first the addresses of the arrays named in
:data:`ARRAYS` (slots ``D_*``), then the integer constants of :data:`INTS`. This module
names those slots, the columns of the per-copy outputs (``S_*``, ``STATUS_*``) and of the
constants (``C_*``), and gives the compiled views over an address (:func:`f64`,
:func:`i64`, :func:`bools`). It holds no state; the periods
(:mod:`~multilift.envs.core.period_mujoco`, :mod:`~multilift.envs.core.period_analytic`),
the scores (:mod:`~multilift.envs.core.kernel_scores`) and the driver all read it.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from multilift.envs.sim.mujoco_capi import as_void_pointer

#: Columns of the per-copy ``scalars`` output.
(S_POSITION_ERROR, S_ANGLE_ERROR, S_REWARD_ALIVE, S_REWARD_POSITION, S_REWARD_ANGLE,
 S_REWARD_EFFORT, S_REWARD, S_TOO_FAR, S_DIVERGED, S_QUAD_QUAD, S_QUAD_GROUND, S_LOAD_GROUND,
 S_CRASHED, S_TRUNCATED, S_ACTION_CLIPPED, S_SATURATED, S_REWARD_POSITION_COARSE,
 S_CAPACITY_MARGIN, S_REWARD_CAPACITY_MARGIN, S_SLACK, S_REWARD_ANGLE_COARSE) = range(21)
N_SCALARS = 21
#: Reward terms: their weights (``weights``) and kernel widths (``widths``), in order.
REWARD_TERMS = ("alive", "position", "position_coarse", "angle", "effort", "capacity_margin",
                "angle_coarse")
REWARD_WIDTHS = ("position_m", "position_coarse_m", "angle_rad", "effort", "capacity_margin_n",
                 "angle_coarse_rad")
#: Per-copy status: stepped; not stepped (non-finite action); singular coordinates.
STATUS_OK, STATUS_BAD_ACTION, STATUS_SINGULAR = 0, 1, 2
#: Columns of ``field_ptrs``: the MjData pointer, the arrays the kernel reads or writes,
#: MuJoCo's warning counters (``MjData.warning.number``), then the copy's own MjModel
#: (copies may differ in masses: domain randomisation).
FIELDS = ("qpos", "qvel", "ctrl", "sensordata", "actuator_force", "xmat")
P_WARNINGS, P_MODEL = len(FIELDS) + 1, len(FIELDS) + 2
N_PTRS = len(FIELDS) + 3
#: Columns of ``noise`` (per body: n quadrotors, then the load): position and velocity
#: noise (uniform [0, 1) draws), rotation axis (normal draws), rotation angle ([0, 1)).
NOISE_WIDTH = 10

#: numba options of every kernel function (cached; numpy's division semantics).
JIT = {"cache": True, "error_model": "numpy"}


# Slots of the descriptor: the addresses of the kernel's arrays, then its constants.
ARRAYS = ("field_ptrs", "sizes", "actions", "act_gain_up", "act_gain_down", "command", "bias",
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
 D_ANALYTIC_P) = range(len(ARRAYS))
INTS = ("num", "n", "m", "k", "width", "level", "rigid", "ideal",
         "system", "row_size", "obs_size", "n_warnings", "warn_qpos", "warn_qvel", "warn_qacc",
         "margin", "n_wrench_f", "n_wrench_i", "obs_margin", "analytic", "axes", "x_size",
         "p_size")
(D_NUM, D_N, D_M, D_K, D_WIDTH, D_LEVEL, D_RIGID, D_IDEAL,
 D_SYSTEM, D_ROW_SIZE, D_OBS_SIZE, D_N_WARNINGS, D_WARN_QPOS, D_WARN_QVEL,
 D_WARN_QACC, D_MARGIN, D_N_WRENCH_F, D_N_WRENCH_I,
 D_OBS_MARGIN, D_ANALYTIC, D_AXES, D_X_SIZE,
 D_P_SIZE) = range(len(ARRAYS), len(ARRAYS) + len(INTS))
#: Arrays that are not float64.
DTYPES = {name: np.dtype(np.int64) for name in (
    "field_ptrs", "sizes", "adr", "quad_body", "load_adr", "tension_adr", "meas_idx",
    "crash_adr", "status", "wrench_i", "quad_sensors")}
DTYPES.update(saturated=np.dtype(np.bool_), angle_mask=np.dtype(np.bool_),
               obs=np.dtype(np.float32))
#: The per-copy arrays (row e belongs to copy e): what a copy of an env carries over.
ROW_ARRAYS = ("actions", "command", "bias", "observer", "saturated", "noise", "ref", "state",
              "meas", "coords", "obs", "scalars", "status", "integral", "noise_amplitude",
              "analytic_x")
#: Entries of ``consts``: physics timestep (s), gravity (m/s^2), tracking-error limit (m),
#: episode duration (s), integral update rate dt/tau (0: no integral observation).
C_TIMESTEP, C_GRAVITY, C_MAX_ERROR, C_DURATION, C_INTEGRAL_RATE = range(5)
N_CONSTS = 5


@nb.njit(inline="always", **JIT)
def f64(desc: np.ndarray, slot: int, shape: tuple) -> np.ndarray:  # type: ignore[type-arg]
    """The float64 array of shape ``shape`` at the address in descriptor slot ``slot``."""
    return nb.carray(as_void_pointer(desc[slot]), shape, np.float64)


@nb.njit(inline="always", **JIT)
def i64(desc: np.ndarray, slot: int, shape: tuple) -> np.ndarray:  # type: ignore[type-arg]
    """The int64 array of shape ``shape`` at the address in descriptor slot ``slot``."""
    return nb.carray(as_void_pointer(desc[slot]), shape, np.int64)


@nb.njit(inline="always", **JIT)
def bools(desc: np.ndarray, slot: int, shape: tuple) -> np.ndarray:  # type: ignore[type-arg]
    """The bool array of shape ``shape`` at the address in descriptor slot ``slot``."""
    return nb.carray(as_void_pointer(desc[slot]), shape, np.bool_)

