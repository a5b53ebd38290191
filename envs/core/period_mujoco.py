"""The step kernel's MuJoCo period: one copy's substeps, state rows and flags.

Compiled and called by the per-copy step of :mod:`~multilift.envs.core.step_kernel`:
the onboard loops and ``mj_step`` (:func:`~multilift.envs.sim.onboard.run_substeps`), then
the true state and the measurement read into rows (:mod:`~multilift.envs.flight.state_row`),
the divergence flag (from MuJoCo's warnings) and the crash contacts (the scene's contact
sensors).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from multilift.envs.core.kernel_layout import (
    C_GRAVITY,
    C_TIMESTEP,
    D_ADR,
    D_BIAS,
    D_COMMAND,
    D_CONSTS,
    D_CRASH_ADR,
    D_FIELD_PTRS,
    D_IDEAL,
    D_LEVEL,
    D_LOAD_ADR,
    D_M,
    D_MEAS_IDX,
    D_MIXER_INV,
    D_N,
    D_N_WARNINGS,
    D_NUM,
    D_OBSERVER,
    D_PARAMS,
    D_QUAD_BODY,
    D_QUAD_ORIGIN,
    D_QUAD_SENSORS,
    D_RIGID,
    D_SATURATED,
    D_SIZES,
    D_TENSION_ADR,
    D_WARN_QACC,
    D_WARN_QPOS,
    D_WARN_QVEL,
    D_WIDTH,
    JIT,
    N_CONSTS,
    N_PTRS,
    P_MODEL,
    P_WARNINGS,
    S_DIVERGED,
    S_LOAD_GROUND,
    S_QUAD_GROUND,
    S_QUAD_QUAD,
    S_SLACK,
    bools,
    f64,
    i64,
)
from multilift.envs.flight.control import N_PARAMS
from multilift.envs.flight.state_row import read_measured_state, read_true_state
from multilift.envs.sim import mujoco_capi, onboard
from multilift.envs.sim.mujoco_capi import as_void_pointer


@nb.njit(inline="always", **JIT)
def crash_contacts(sc: np.ndarray, sensordata: np.ndarray, crash_adr: np.ndarray,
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



@nb.njit(inline="always", **JIT)
def instability_count(desc: np.ndarray, ptr: np.ndarray) -> int:
    """How often MuJoCo has flagged bad qpos, qvel or qacc in this MjData (its warnings)."""
    # MjWarningStat is {int lastinfo; int number}: the view starts at warning[0].number.
    number = nb.carray(as_void_pointer(ptr[P_WARNINGS]), (2 * desc[D_N_WARNINGS],),
                       np.int32)
    return (number[2 * desc[D_WARN_QPOS]] + number[2 * desc[D_WARN_QVEL]]
            + number[2 * desc[D_WARN_QACC]])



@nb.njit(**JIT)
def run_mujoco_period(e: int, desc: np.ndarray, n_substeps: int, st: np.ndarray,
                   me: np.ndarray, sc: np.ndarray) -> float:
    """MuJoCo backends: run copy e's period, read its state and measurement, set its flags.

    Divergence: a non-finite state, or MuJoCo found one during the period (it then warns
    and resets the data). Crash contacts: the scene's contact sensors. Returns the time.
    """
    num, n, m = desc[D_NUM], desc[D_N], desc[D_M]
    rigid = desc[D_RIGID] != 0
    ptr = i64(desc, D_FIELD_PTRS, (num, N_PTRS))[e]
    sizes = i64(desc, D_SIZES, (6,))
    qpos = nb.carray(as_void_pointer(ptr[1]), (sizes[0],), np.float64)
    qvel = nb.carray(as_void_pointer(ptr[2]), (sizes[1],), np.float64)
    ctrl = nb.carray(as_void_pointer(ptr[3]), (sizes[2],), np.float64)
    sensordata = nb.carray(as_void_pointer(ptr[4]), (sizes[3],), np.float64)
    actuator_force = nb.carray(as_void_pointer(ptr[5]), (sizes[4],), np.float64)
    xmat = nb.carray(as_void_pointer(ptr[6]), (sizes[5],), np.float64)
    adr = i64(desc, D_ADR, (n, 3))
    quad_sensors = i64(desc, D_QUAD_SENSORS, (n, 4))
    consts = f64(desc, D_CONSTS, (N_CONSTS,))
    unstable = instability_count(desc, ptr)
    if n_substeps > 0:
        onboard.run_substeps(
            ptr[P_MODEL], ptr[0], n_substeps, desc[D_LEVEL], rigid,
            f64(desc, D_COMMAND, (num, n, desc[D_WIDTH]))[e],
            f64(desc, D_BIAS, (num, n, 3))[e], f64(desc, D_PARAMS, (n, N_PARAMS)),
            f64(desc, D_MIXER_INV, (4, 4)), adr, qpos, qvel, ctrl,
            f64(desc, D_OBSERVER, (num, n, 9))[e], consts[C_TIMESTEP], consts[C_GRAVITY],
            bools(desc, D_SATURATED, (num, n))[e], sensordata, quad_sensors,
        )
    time = mujoco_capi.read_clock(ptr[P_MODEL], ptr[0])
    read_true_state(
        time, qpos, qvel, sensordata, actuator_force, xmat, rigid, adr,
        i64(desc, D_QUAD_BODY, (n,)), f64(desc, D_QUAD_ORIGIN, (n, 3)),
        i64(desc, D_LOAD_ADR, (2,)), i64(desc, D_TENSION_ADR, (m,)), st, quad_sensors,
    )
    if desc[D_IDEAL] == 0:
        read_measured_state(time, sensordata, i64(desc, D_MEAS_IDX, (n + 1, 13)), m,
                                    me)
    finite = True
    for j in range(qpos.shape[0]):
        finite = finite and np.isfinite(qpos[j])
    sc[S_DIVERGED] = 1.0 if not finite or instability_count(desc, ptr) > unstable else 0.0
    crash_contacts(sc, sensordata, i64(desc, D_CRASH_ADR, (n + n * (n - 1) // 2 + 1,)), n)
    sc[S_SLACK] = 0.0  # a MuJoCo cable goes slack and flies on
    return time

