"""The step kernel's scores of one copy: tracking errors, reward terms, capacity margin.

Compiled and called by the per-copy step of :mod:`~multilift.envs.core.step_kernel` after the
period: the true tracking errors, the shaping reward terms and the too-far flag
(:func:`score`); the capacity margin gamma of the true state
(:func:`capacity_margin`: :func:`~multilift.envs.models.wrench.system.packed_margin`, the
wrench package's compiled code, called only by the kernel variants that compute it), its
reward term and its optional observation entries (:func:`margin_outputs`).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from multilift.envs.core.kernel_layout import (
    D_N_WRENCH_F,
    D_N_WRENCH_I,
    D_OBS_HIGH,
    D_OBS_LOW,
    D_OBS_MARGIN,
    D_OBS_SCALE,
    D_WRENCH_F,
    D_WRENCH_I,
    JIT,
    S_ANGLE_ERROR,
    S_CAPACITY_MARGIN,
    S_POSITION_ERROR,
    S_REWARD_ANGLE,
    S_REWARD_ANGLE_COARSE,
    S_REWARD_CAPACITY_MARGIN,
    S_REWARD_EFFORT,
    S_REWARD_POSITION,
    S_REWARD_POSITION_COARSE,
    S_TOO_FAR,
    f64,
    i64,
)
from multilift.envs.flight.state_row import K_LOAD_POS, K_TENSION, row_offsets
from multilift.envs.models.rotations import quat_to_rot, wrap_angle
from multilift.envs.models.wrench.system import packed_margin


@nb.njit(**JIT)
def score(sc: np.ndarray, ref: np.ndarray, q_true: np.ndarray, st: np.ndarray,
           angle_mask: np.ndarray, weights: np.ndarray, widths: np.ndarray, effort: float,
           n: int, m: int, max_error: float) -> None:
    """Write the true tracking errors, the shaping reward terms and the too-far flag.

    Each shaping term is its weight times a kernel in (0, 1] of an error: exp(-(e/w)^2)
    for the load position (m) and the coordinate angles (rad), each with a fine and a
    coarse width,
    exp(-(|a|^2/n)/w) for the effort. The alive term needs the crash flags: the caller
    adds it and zeroes the terms of a crashed step.
    """
    o_lp = row_offsets(n, m)[K_LOAD_POS]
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
    sc[S_REWARD_ANGLE_COARSE] = weights[6] * np.exp(-ang2 / widths[5] ** 2)
    sc[S_REWARD_EFFORT] = weights[4] * np.exp(-effort / n / widths[3])
    far2 = 0.0
    for c in range(3):
        far2 += (st[o_lp + c] - ref[0, c]) ** 2
    sc[S_TOO_FAR] = 1.0 if far2 > max_error * max_error else 0.0



@nb.njit(inline="always", **JIT)
def capacity_margin(desc: np.ndarray, st: np.ndarray, load_acc: np.ndarray, n: int,
                     m: int) -> float:
    """Capacity margin gamma (N) of a true state row at the load acceleration ``load_acc``.

    :func:`~multilift.envs.models.wrench.system.packed_margin` of the env's model (the
    computation of the numpy API); NaN where it needs the support-function method.
    """
    (_, o_qp, _, _, _, o_lp, _, o_lq, _, _, _, _) = row_offsets(n, m)
    rot = np.empty((3, 3))
    quat_to_rot(st[o_lq], st[o_lq + 1], st[o_lq + 2], st[o_lq + 3], rot)
    return packed_margin(f64(desc, D_WRENCH_F, (desc[D_N_WRENCH_F],)),
                         i64(desc, D_WRENCH_I, (desc[D_N_WRENCH_I],)),
                         st[o_qp: o_qp + 3 * n].reshape((n, 3)), st[o_lp: o_lp + 3], rot,
                         load_acc)



@nb.njit(inline="always", **JIT)
def margin_outputs(desc: np.ndarray, sc: np.ndarray, ob: np.ndarray, st: np.ndarray,
                    gamma: float, n: int, m: int, obs_size: int, weight: float,
                    width: float) -> None:
    """Write gamma (N; NaN when not computed), its reward term and its observation entries.

    The reward term is ``weight (1 - exp(-gamma / width))`` for gamma > 0, else 0; the
    observation's optional last m + 1 entries are gamma (0 where it is NaN) and the true
    cable tensions, scaled and clipped like the others.
    """
    sc[S_CAPACITY_MARGIN] = gamma
    sc[S_REWARD_CAPACITY_MARGIN] = 0.0
    if weight > 0.0 and gamma > 0.0:
        sc[S_REWARD_CAPACITY_MARGIN] = weight * (1.0 - np.exp(-gamma / width))
    if desc[D_OBS_MARGIN] != 0:
        o_t = row_offsets(n, m)[K_TENSION]
        scale, low = f64(desc, D_OBS_SCALE, (obs_size,)), f64(desc, D_OBS_LOW, (obs_size,))
        high = f64(desc, D_OBS_HIGH, (obs_size,))
        for j in range(m + 1):
            o = obs_size - m - 1 + j
            value = (0.0 if np.isnan(gamma) else gamma) if j == 0 else st[o_t + j - 1]
            ob[o] = min(max(value * scale[o], low[o]), high[o])

