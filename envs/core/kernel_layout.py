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

from multilift.envs.models import JIT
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


#: The kernel's arrays, in descriptor order: name, dtype, and whether it has one row per
#: copy (row e belongs to copy e: what a copy of an env carries over). The ``D_*`` slots
#: below, :data:`ARRAYS`, :data:`DTYPES` and :data:`ROW_ARRAYS` are derived from it.
ARRAY_TABLE: tuple[tuple[str, str, bool], ...] = (
    ("field_ptrs", "int64", False), ("sizes", "int64", False), ("actions", "float64", True),
    ("act_gain_up", "float64", False), ("act_gain_down", "float64", False),
    ("command", "float64", True), ("bias", "float64", True), ("params", "float64", False),
    ("mixer_inv", "float64", False), ("observer", "float64", True),
    ("saturated", "bool", True), ("adr", "int64", False), ("quad_body", "int64", False),
    ("quad_origin", "float64", False), ("load_adr", "int64", False),
    ("tension_adr", "int64", False), ("meas_idx", "int64", False),
    ("crash_adr", "int64", False), ("noise", "float64", True),
    ("noise_amplitude", "float64", True), ("model_params", "float64", False),
    ("angle_mask", "bool", False), ("ref", "float64", True), ("weights", "float64", False),
    ("state", "float64", True), ("meas", "float64", True), ("coords", "float64", True),
    ("obs", "float32", True), ("scalars", "float64", True), ("status", "int64", True),
    ("consts", "float64", False), ("act_trim", "float64", False),
    ("widths", "float64", False), ("obs_scale", "float64", False),
    ("obs_low", "float64", False), ("obs_high", "float64", False),
    ("integral", "float64", True), ("wrench_f", "float64", False),
    ("wrench_i", "int64", False), ("quad_sensors", "int64", False),
    ("analytic_x", "float64", True), ("analytic_p", "float64", False),
)
#: The kernel's integer constants, in descriptor order after the arrays.
INTS = ("num", "n", "m", "k", "width", "level", "rigid", "ideal", "system", "row_size",
        "obs_size", "n_warnings", "warn_qpos", "warn_qvel", "warn_qacc", "n_wrench_f",
        "n_wrench_i", "obs_margin", "axes", "x_size", "p_size")
ARRAYS = tuple(name for name, _, _ in ARRAY_TABLE)
#: The dtype of each array.
DTYPES = {name: np.dtype(dtype) for name, dtype, _ in ARRAY_TABLE}
#: The per-copy arrays (row e belongs to copy e): what a copy of an env carries over.
ROW_ARRAYS = tuple(name for name, _, per_copy in ARRAY_TABLE if per_copy)
#: Every slot by name: the arrays', then the constants'.
SLOTS = {name: slot for slot, name in enumerate(ARRAYS + INTS)}


def _slot(name: str) -> int:
    """The descriptor slot of an array or constant of the tables (KeyError if none)."""
    return SLOTS[name]


# The slots, one constant each (compile-time constants for numba), named D_<NAME>.
D_FIELD_PTRS, D_SIZES, D_ACTIONS = _slot("field_ptrs"), _slot("sizes"), _slot("actions")
D_ACT_GAIN_UP, D_ACT_GAIN_DOWN = _slot("act_gain_up"), _slot("act_gain_down")
D_COMMAND, D_BIAS, D_PARAMS = _slot("command"), _slot("bias"), _slot("params")
D_MIXER_INV, D_OBSERVER, D_SATURATED = _slot("mixer_inv"), _slot("observer"), _slot("saturated")
D_ADR, D_QUAD_BODY, D_QUAD_ORIGIN = _slot("adr"), _slot("quad_body"), _slot("quad_origin")
D_LOAD_ADR, D_TENSION_ADR = _slot("load_adr"), _slot("tension_adr")
D_MEAS_IDX, D_CRASH_ADR, D_NOISE = _slot("meas_idx"), _slot("crash_adr"), _slot("noise")
D_NOISE_AMPLITUDE, D_MODEL_PARAMS = _slot("noise_amplitude"), _slot("model_params")
D_ANGLE_MASK, D_REF, D_WEIGHTS = _slot("angle_mask"), _slot("ref"), _slot("weights")
D_STATE, D_MEAS, D_COORDS, D_OBS = _slot("state"), _slot("meas"), _slot("coords"), _slot("obs")
D_SCALARS, D_STATUS, D_CONSTS = _slot("scalars"), _slot("status"), _slot("consts")
D_ACT_TRIM, D_WIDTHS, D_OBS_SCALE = _slot("act_trim"), _slot("widths"), _slot("obs_scale")
D_OBS_LOW, D_OBS_HIGH, D_INTEGRAL = _slot("obs_low"), _slot("obs_high"), _slot("integral")
D_WRENCH_F, D_WRENCH_I = _slot("wrench_f"), _slot("wrench_i")
D_QUAD_SENSORS, D_ANALYTIC_X = _slot("quad_sensors"), _slot("analytic_x")
D_ANALYTIC_P = _slot("analytic_p")
D_NUM, D_N, D_M, D_K, D_WIDTH = _slot("num"), _slot("n"), _slot("m"), _slot("k"), _slot("width")
D_LEVEL, D_RIGID, D_IDEAL, D_SYSTEM = _slot("level"), _slot("rigid"), _slot("ideal"), _slot(
    "system")
D_ROW_SIZE, D_OBS_SIZE, D_N_WARNINGS = _slot("row_size"), _slot("obs_size"), _slot("n_warnings")
D_WARN_QPOS, D_WARN_QVEL, D_WARN_QACC = _slot("warn_qpos"), _slot("warn_qvel"), _slot(
    "warn_qacc")
D_N_WRENCH_F, D_N_WRENCH_I = _slot("n_wrench_f"), _slot("n_wrench_i")
D_OBS_MARGIN, D_AXES = _slot("obs_margin"), _slot("axes")
D_X_SIZE, D_P_SIZE = _slot("x_size"), _slot("p_size")


def descriptor(arrays: dict[str, np.ndarray], ints: dict[str, int]) -> np.ndarray:
    """The descriptor of the tables' arrays (their addresses) and integer constants.

    Raises:
        TypeError: An array is missing, not C-contiguous or not of its table dtype.
        ValueError: The constants are not exactly those of :data:`INTS`.
    """
    for name in ARRAYS:
        arr = arrays[name]
        if arr.dtype != DTYPES[name] or not arr.flags.c_contiguous:
            raise TypeError(f"step kernel array {name} must be C-contiguous {DTYPES[name]}, "
                            f"got {arr.dtype}")
    if set(ints) != set(INTS):
        raise ValueError(f"step kernel constants {sorted(set(ints) ^ set(INTS))} are not "
                         "(only) those of kernel_layout.INTS")
    return np.array([arrays[name].ctypes.data for name in ARRAYS]
                    + [int(ints[name]) for name in INTS], dtype=np.int64)

#: Entries of ``consts``: physics timestep (s), gravity (m/s^2), tracking-error limit (m),
#: episode duration (s), integral update rate dt/tau (0: no integral observation).
C_TIMESTEP, C_GRAVITY, C_MAX_ERROR, C_DURATION, C_INTEGRAL_RATE = range(5)
N_CONSTS = 5


@nb.njit(inline="always", **JIT)
def model_param_rows(n: int) -> int:
    """Rows (of 3) of ``model_params`` for a team of n: the Fly-Crane's 6, or n anchors."""
    return max(6, n)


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

