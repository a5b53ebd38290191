"""The named state as one flat row, read from MjData arrays by compiled code.

:meth:`~multilift.envs.sim.simulation.CableSimulation.physical_state`, the analytic
backend and the env's step kernel read the true state (and the mocap measurement) with
these functions, so there is one reader. A row holds, in this order (n quadrotors, m
cables; SI units, world frame unless said)::

    time (1) | quad_pos (3n) | quad_vel (3n) | quad_quat (4n, w x y z) |
    quad_omega (3n, body) | load_pos (3) | load_vel (3) | load_quat (4) |
    load_omega (3, body) | cable_tension (m) | thrust (3n)

A measurement row has the same layout; it leaves ``cable_tension`` and ``thrust`` at 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import NDArray

from multilift.envs.models.rotations import quat_to_rot

FloatArray = NDArray[np.float64]

#: The keys of a state row in order, with their shapes given n and m.
STATE_KEYS = ("time", "quad_pos", "quad_vel", "quad_quat", "quad_omega", "load_pos",
              "load_vel", "load_quat", "load_omega", "cable_tension", "thrust")
#: Keys a measurement has (a mocap system measures poses and velocities only).
MEASURED_KEYS = STATE_KEYS[:9]
#: Positions of keys in :data:`STATE_KEYS` (and in :func:`row_offsets`) the kernel uses.
K_LOAD_POS = STATE_KEYS.index("load_pos")
K_TENSION = STATE_KEYS.index("cable_tension")


@nb.njit(cache=True, inline="always")
def row_offsets(n: int, m: int) -> tuple[int, int, int, int, int, int, int, int, int, int,
                                          int, int]:
    """Start of each key of :data:`STATE_KEYS` in a row, then the row size."""
    quad_pos = 1
    quad_vel = quad_pos + 3 * n
    quad_quat = quad_vel + 3 * n
    quad_omega = quad_quat + 4 * n
    load_pos = quad_omega + 3 * n
    tension = load_pos + 13
    thrust = tension + m
    return (0, quad_pos, quad_vel, quad_quat, quad_omega, load_pos, load_pos + 3,
            load_pos + 6, load_pos + 10, tension, thrust, thrust + 3 * n)


def row_shapes(n: int, m: int) -> dict[str, tuple[int, ...]]:
    """Shape of each key of a row (``time`` is a scalar)."""
    return {"time": (), "quad_pos": (n, 3), "quad_vel": (n, 3), "quad_quat": (n, 4),
            "quad_omega": (n, 3), "load_pos": (3,), "load_vel": (3,), "load_quat": (4,),
            "load_omega": (3,), "cable_tension": (m,), "thrust": (n, 3)}


def key_slice(n: int, m: int, key: str) -> slice:
    """Where ``key`` lies in a row."""
    starts = row_offsets(n, m)
    k = STATE_KEYS.index(key)
    return slice(starts[k], starts[k + 1])


def split_row(row: FloatArray, n: int, m: int, keys: tuple[str, ...] = STATE_KEYS
              ) -> dict[str, FloatArray]:
    """The named arrays of a row (..., row_size), as fresh copies (..., *shape).

    Leading axes are kept: the rows of N copies (N, row_size) give arrays (N, *shape)
    (``time`` (N,); a 0-d array for one row).
    """
    starts = row_offsets(n, m)
    shapes = row_shapes(n, m)
    lead = row.shape[:-1]
    out = {}
    for k, key in enumerate(STATE_KEYS):
        if key in keys:
            out[key] = row[..., starts[k]: starts[k + 1]].reshape(lead + shapes[key]).copy()
    return out


@nb.njit(cache=True, inline="always")
def read_true_state(
    time: float, qpos: np.ndarray, qvel: np.ndarray, sensordata: np.ndarray,
    actuator_force: np.ndarray, xmat: np.ndarray, rigid: bool, adr: np.ndarray,
    quad_body: np.ndarray, quad_origin: np.ndarray, load_adr: np.ndarray,
    tension_adr: np.ndarray, row: np.ndarray, quad_sensors: np.ndarray,
) -> None:
    """Write the true state into ``row``.

    Args:
        time: Simulation time, s.
        qpos: ``MjData.qpos``.
        qvel: ``MjData.qvel``.
        sensordata: ``MjData.sensordata`` (the tendon limit forces are read from it).
        actuator_force: ``MjData.actuator_force`` (rotor thrusts or force actuators).
        xmat: ``MjData.xmat`` flattened (nbody * 9,).
        rigid: Free-joint quadrotors with rotors (True) or slide-joint point masses.
        adr: Per-quadrotor qpos, qvel and ctrl addresses (n, 3).
        quad_body: Body id of each quadrotor (n,).
        quad_origin: Body positions of slide-joint quadrotors (n, 3), 0 for the others.
        load_adr: The load's free joint qpos and qvel addresses (2,).
        tension_adr: Sensordata address of each cable's limit force (m,).
        row: Output row (see the module docstring).
        quad_sensors: Sensordata addresses (n, 4) of the onboard position, quaternion,
            linear velocity and gyro sensors of ball-mounted quadrotors (read from there,
            fresh after ``mj_step1``); -1 for quadrotors read from their own joints.
    """
    n, m = adr.shape[0], tension_adr.shape[0]
    (_, o_qp, o_qv, o_qq, o_qw, o_lp, o_lv, o_lq, o_lw, o_ten, o_thr, _) = row_offsets(n, m)
    row[0] = time
    for i in range(n):
        qa, va, ca = adr[i, 0], adr[i, 1], adr[i, 2]
        pos, p_at, vel, v_at, quat, q_at, w_at = (qpos, qa, qvel, va, qpos, qa + 3, va + 3)
        sa = quad_sensors[i]
        if sa[0] >= 0:
            pos, p_at, vel, v_at, quat, q_at, w_at = (sensordata, sa[0], sensordata, sa[2],
                                                      sensordata, sa[1], sa[3])
        for a in range(3):
            row[o_qp + 3 * i + a] = quad_origin[i, a] + pos[p_at + a]
            row[o_qv + 3 * i + a] = vel[v_at + a]
        if rigid:
            for a in range(4):
                row[o_qq + 4 * i + a] = quat[q_at + a]
            total = 0.0
            for k in range(4):
                total += actuator_force[ca + k]
            b = 9 * quad_body[i]
            for a in range(3):
                row[o_qw + 3 * i + a] = vel[w_at + a]
                row[o_thr + 3 * i + a] = xmat[b + 3 * a + 2] * total  # f R e3
        else:
            row[o_qq + 4 * i] = 1.0
            for a in range(3):
                row[o_qq + 4 * i + 1 + a] = 0.0
                row[o_qw + 3 * i + a] = 0.0
                row[o_thr + 3 * i + a] = actuator_force[ca + a]
    lq, lv = load_adr[0], load_adr[1]
    for a in range(3):
        row[o_lp + a] = qpos[lq + a]
        row[o_lv + a] = qvel[lv + a]
        row[o_lw + a] = qvel[lv + 3 + a]
    for a in range(4):
        row[o_lq + a] = qpos[lq + 3 + a]
    for j in range(m):
        row[o_ten + j] = abs(sensordata[tension_adr[j]])


@nb.njit(cache=True, inline="always")
def read_measured_state(
    time: float, sensordata: np.ndarray, meas_idx: np.ndarray, m: int, row: np.ndarray
) -> None:
    """Write what the mocap sensors report (sampled, delayed; no noise) into ``row``.

    Args:
        time: Simulation time, s.
        sensordata: ``MjData.sensordata``.
        meas_idx: Sensordata address of each body's (n quadrotors, then the load)
            position (3), quaternion (4), linear (3) and angular velocity (3), (n + 1, 13).
        m: Number of cables (the row's tension and thrust stay 0).
        row: Output row; angular velocities are rotated into the body frame.
    """
    n = meas_idx.shape[0] - 1
    (_, o_qp, o_qv, o_qq, o_qw, o_lp, o_lv, o_lq, o_lw, o_ten, _, size) = row_offsets(n, m)
    row[0] = time
    rot = np.empty((3, 3))
    for b in range(n + 1):
        o_p, o_v = (o_qp + 3 * b, o_qv + 3 * b) if b < n else (o_lp, o_lv)
        o_q, o_w = (o_qq + 4 * b, o_qw + 3 * b) if b < n else (o_lq, o_lw)
        idx = meas_idx[b]
        for a in range(3):
            row[o_p + a] = sensordata[idx[a]]
            row[o_v + a] = sensordata[idx[7 + a]]
        w, x, y, z = (sensordata[idx[3]], sensordata[idx[4]], sensordata[idx[5]],
                      sensordata[idx[6]])
        row[o_q], row[o_q + 1], row[o_q + 2], row[o_q + 3] = w, x, y, z
        wx, wy, wz = sensordata[idx[10]], sensordata[idx[11]], sensordata[idx[12]]
        # R^T omega_world with R of the measured quaternion.
        quat_to_rot(w, x, y, z, rot)
        for a in range(3):
            row[o_w + a] = rot[0, a] * wx + rot[1, a] * wy + rot[2, a] * wz
    for k in range(o_ten, size):
        row[k] = 0.0


@dataclass(frozen=True)
class StateLayout:
    """Where each quantity of a state row lives in MjData (or the analytic state vector).

    The compiled readers of this module take these tables; the
    env's step kernel reads every copy of a batch with the same ones (one model).
    """

    n: int
    m: int
    rigid: bool
    adr: NDArray[np.int64]  # (n, 3): each quadrotor's qpos, qvel and ctrl start
    quad_body: NDArray[np.int64]  # (n,) body ids
    quad_origin: FloatArray  # (n, 3) body positions of slide-joint quads, 0 for free joints
    load_adr: NDArray[np.int64]  # (2,) the load's free joint qpos and qvel addresses
    tension_adr: NDArray[np.int64]  # (m,) into sensordata
    meas_idx: NDArray[np.int64]  # (n + 1, 13) into sensordata: pos, quat, linvel, angvel
    crash_adr: NDArray[np.int64]  # into sensordata: n quad-floor, n(n-1)/2 quad-quad, load-floor
    # (n, 4) into sensordata: onboard pos, quat, linvel, gyro of ball-mounted quads, else -1
    quad_sensors: NDArray[np.int64]

    @property
    def row_size(self) -> int:
        """Length of a state row."""
        return int(row_offsets(self.n, self.m)[-1])
