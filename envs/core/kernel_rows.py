"""What the step kernel computes from a copy's state rows, one function each.

Compiled (numba) and called by :mod:`multilift.envs.core.step_kernel`'s per-copy step:
the measurement noise, the system's controller coordinates of a row, the action's
finiteness, clipping and effort, and the scaled, bounded observation. The larger ones are
functions of their own rather than inlined, so that numba compiles them once for every
variant of the step and for both rows (measured and true) it reads coordinates of.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from multilift.envs.flight import state_row
from multilift.envs.models import JIT as _JIT
from multilift.envs.models.compiled_coordinates import (
    acts_coordinates,
    flycrane_coordinates,
    plate_coordinates,
)
from multilift.envs.models.rotations import quat_to_rot, wrap_angle


@nb.njit(**_JIT)
def add_noise(row: np.ndarray, noise: np.ndarray, amplitude: np.ndarray, n: int,
               m: int) -> None:
    """Uniform noise on positions and velocities, a uniform-angle rotation on attitudes."""
    (_, o_qp, o_qv, o_qq, _, o_lp, o_lv, o_lq, _, _, _, _) = state_row.row_offsets(n, m)
    for b in range(n + 1):
        o_p, o_v, o_q = (o_qp + 3 * b, o_qv + 3 * b, o_qq + 4 * b) if b < n else (
            o_lp, o_lv, o_lq)
        for a in range(3):
            row[o_p + a] += amplitude[0] * (2.0 * noise[b, a] - 1.0)
            row[o_v + a] += amplitude[1] * (2.0 * noise[b, 3 + a] - 1.0)
        if amplitude[2] > 0.0:
            ax, ay, az = noise[b, 6], noise[b, 7], noise[b, 8]
            norm = np.sqrt(ax * ax + ay * ay + az * az)
            half = 0.5 * amplitude[2] * (2.0 * noise[b, 9] - 1.0)
            s = np.sin(half) / norm
            w1, x1, y1, z1 = np.cos(half), s * ax, s * ay, s * az
            w2, x2, y2, z2 = row[o_q], row[o_q + 1], row[o_q + 2], row[o_q + 3]
            w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
            x = w1 * x2 + w2 * x1 + y1 * z2 - z1 * y2
            y = w1 * y2 + w2 * y1 + z1 * x2 - x1 * z2
            z = w1 * z2 + w2 * z1 + x1 * y2 - y1 * x2
            inv = 1.0 / np.sqrt(w * w + x * x + y * y + z * z)
            row[o_q], row[o_q + 1], row[o_q + 2], row[o_q + 3] = (w * inv, x * inv, y * inv,
                                                                  z * inv)


@nb.njit(**_JIT)
def row_coordinates(system: int, row: np.ndarray, n: int, m: int, model_params: np.ndarray,
                 q: np.ndarray, q_dot: np.ndarray) -> bool:
    """The system's controller coordinates of a state or measurement row.

    ``system``: the index of a closed form of
    :data:`~multilift.envs.core.system_spec.COORDINATE_FORMS`: 0 ``point_load`` (the ACTS
    paper's, any team on a point mass), 1 ``anchor_pairs`` (the Fly-Crane's and the FPR's),
    2 ``plate`` (``model_params`` holds its anchors).
    """
    (_, o_qp, o_qv, o_qq, _, o_lp, o_lv, o_lq, o_lw, _, _, _) = state_row.row_offsets(n, m)
    quad_pos = row[o_qp: o_qp + 3 * n].reshape((n, 3))
    quad_vel = row[o_qv: o_qv + 3 * n].reshape((n, 3))
    if system == 0:
        return acts_coordinates(quad_pos, quad_vel, row[o_lp: o_lp + 3], row[o_lv: o_lv + 3],
                                q, q_dot)
    rot = np.empty((3, 3))
    quat_to_rot(row[o_lq], row[o_lq + 1], row[o_lq + 2], row[o_lq + 3], rot)
    if system == 2:  # a plate team: the anchors are the model's constants
        return plate_coordinates(quad_pos, quad_vel, row[o_lp: o_lp + 3], row[o_lv: o_lv + 3],
                                 rot, row[o_lw: o_lw + 3], model_params, q, q_dot)
    return flycrane_coordinates(quad_pos, quad_vel, row[o_lp: o_lp + 3], row[o_lv: o_lv + 3],
                                rot, row[o_lw: o_lw + 3], model_params[0:3],
                                model_params[3:6], q, q_dot)


@nb.njit(inline="always", **_JIT)
def action_effort(a: np.ndarray) -> tuple[bool, bool, float]:
    """Whether the action is finite, whether clipping to [-1, 1] changes it, and |a_c|^2."""
    finite, clipped, effort = True, False, 0.0
    for j in range(a.shape[0]):
        if not np.isfinite(a[j]):
            finite = False
        c = min(max(a[j], -1.0), 1.0)
        clipped = clipped or c != a[j]
        effort += c * c
    return finite, clipped, effort


@nb.njit(**_JIT)
def observe(ob: np.ndarray, ref: np.ndarray, q: np.ndarray, q_dot: np.ndarray,
             me: np.ndarray, angle_mask: np.ndarray, n: int, m: int, rigid: bool,
             integral: np.ndarray, with_integral: bool, scale: np.ndarray, low: np.ndarray,
             high: np.ndarray) -> None:
    """Write the observation (float32) of a copy's measured coordinates and state.

    Layout (the named table of :mod:`~multilift.envs.core.observation_layout`, which
    must follow this order): e_q (angles wrapped), e_qdot, qddot_d, quadrotor positions
    relative to the load, quadrotor velocities, load velocity, for rigid bodies the
    thrust axes, and optionally the low-passed load position error; each entry times
    ``scale``, then clipped to [``low``, ``high``].
    """
    (_, o_qp, o_qv, o_qq, _, o_lp, o_lv, _, _, _, _, _) = state_row.row_offsets(n, m)
    k = angle_mask.shape[0]
    for j in range(k):
        err = ref[0, j] - q[j]
        ob[j] = wrap_angle(err) if angle_mask[j] else err
        ob[k + j] = ref[1, j] - q_dot[j]
        ob[2 * k + j] = ref[2, j]
    o = 3 * k
    for i in range(n):
        for c in range(3):
            ob[o + 3 * i + c] = me[o_qp + 3 * i + c] - me[o_lp + c]
            ob[o + 3 * n + 3 * i + c] = me[o_qv + 3 * i + c]
    o += 6 * n
    for c in range(3):
        ob[o + c] = me[o_lv + c]
    o += 3
    if rigid:
        rot = np.empty((3, 3))
        for i in range(n):
            quat_to_rot(me[o_qq + 4 * i], me[o_qq + 4 * i + 1], me[o_qq + 4 * i + 2],
                        me[o_qq + 4 * i + 3], rot)
            for c in range(3):
                ob[o + 3 * i + c] = rot[c, 2]
        o += 3 * n
    if with_integral:
        for c in range(3):
            ob[o + c] = integral[c]
    for j in range(ob.shape[0]):
        ob[j] = min(max(ob[j] * scale[j], low[j]), high[j])
