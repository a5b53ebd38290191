"""One control period of the analytic backend, its state row and its end-of-episode flags.

Compiled, called per copy by :mod:`multilift.envs.core.step_kernel` (the same per-copy
step as the MuJoCo backends, so the action map, measurement, coordinates, observation and
reward are one implementation). Per physics substep: the onboard loops of every
quadrotor (:func:`multilift.envs.flight.control.onboard_step`: the ``ideal_thrust``
branch, the thrust vector acting at the centre of mass; with the attitude lag the
``rigid_body`` branch on each quadrotor's attitude state, its rotors giving the thrust),
then one step of :mod:`multilift.envs.analytic.dynamics`.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from multilift.envs.analytic.dynamics import (
    N_ATTITUDE,
    N_SCRATCH,
    accelerations,
    integrate,
    integrate_attitudes,
    p_offsets,
    rotor_thrust_vectors,
    x_offsets,
)
from multilift.envs.flight import control, state_row
from multilift.envs.models import JIT as _JIT


@nb.njit(**_JIT)
def run_period(x: np.ndarray, p: np.ndarray, n: int, m: int, n_substeps: int, level: int,
               command: np.ndarray, bias: np.ndarray, params: np.ndarray,
               mixer_inv: np.ndarray, adr: np.ndarray, observer: np.ndarray, h: float,
               gravity: float, saturated: np.ndarray) -> tuple[bool, float]:
    """Run ``n_substeps`` physics steps of one copy (0: only solve the present tensions).

    Args:
        x: The copy's state vector (:func:`~multilift.envs.analytic.dynamics.x_offsets`).
        p: Constants vector (:func:`~multilift.envs.analytic.dynamics.p_offsets`).
        n: Number of quadrotors.
        m: Number of cables.
        n_substeps: Physics steps to run.
        level: Action level code (:data:`multilift.envs.flight.control.LEVEL_CODE`).
        command: Physical command (n, 3).
        bias: Low-level disturbance force (n, 3), N.
        params: Per-quadrotor onboard parameters (n, N_PARAMS).
        mixer_inv: Inverse allocation matrix (4, 4) of the attitude lag's rotors.
        adr: Per-quadrotor offsets into x (n, 3): attitude, velocity, and where the
            onboard step writes (the thrust vector; the rotor thrusts with the lag).
        observer: Momentum-observer state (n, 9).
        h: Physics timestep, s.
        gravity: Gravity magnitude, m/s^2.
        saturated: Per-quadrotor flags (n,), set when a limit clipped a command.

    Returns:
        Whether every constraint solve succeeded, and the least tension met (N; 0 where a
        cable was slack).
    """
    acc = np.empty((n + 2, 3))
    scratch = np.empty((N_SCRATCH, m, 3))
    a_mat, lam, rot = np.empty((m, m)), np.empty(m), np.empty((3, 3))
    fd = np.empty(3)
    o_ten = x_offsets(n, m)[8]
    lag = p[p_offsets(n, m)[12]] != 0.0
    # The shared onboard step reads x: at adr for a point mass; with the lag where its
    # "sensors" say (quaternion, world velocity, body rates), as a ball-mounted one's.
    own_state = np.full((n, 4), -1, dtype=np.int64)
    if lag:
        for i in range(n):
            own_state[i] = (0, adr[i, 0], adr[i, 1], adr[i, 0] + 4)
    ok, least = True, np.inf
    for _ in range(max(n_substeps, 1)):
        if n_substeps > 0:
            for i in range(n):
                control.onboard_step(i, level, lag, command, bias, params, mixer_inv, adr,
                                     x, x, x, observer, h, gravity, saturated, fd, rot, x,
                                     own_state)
        if lag:
            rotor_thrust_vectors(x, p, n, m, rot)
        ok = accelerations(x, p, n, m, acc, scratch, a_mat, lam, rot) and ok
        for j in range(m):
            least = min(least, x[o_ten + j])
        if n_substeps > 0:
            integrate(x, p, n, m, acc, h)
            if lag:
                integrate_attitudes(x, p, n, m, h)
        if not ok:
            break
    return ok, least


@nb.njit(inline="always", **_JIT)
def thrust_axis_quat(f0: float, f1: float, f2: float, row: np.ndarray, o: int) -> None:
    """Zero-yaw attitude (w x y z) whose body z axis is along the thrust (identity at 0).

    The attitude a quadrotor holds to apply that thrust (the onboard loop's R_d, yaw 0);
    it is what the observation's thrust axes and ``physical_state()["quad_quat"]`` report.
    """
    norm = np.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
    if norm < 1e-9:
        row[o], row[o + 1], row[o + 2], row[o + 3] = 1.0, 0.0, 0.0, 0.0
        return
    b3x, b3y, b3z = f0 / norm, f1 / norm, f2 / norm
    inv = 1.0 / np.sqrt(b3z * b3z + b3y * b3y)
    b2x, b2y, b2z = 0.0, b3z * inv, -b3y * inv
    b1x, b1y, b1z = b2y * b3z - b2z * b3y, b2z * b3x - b2x * b3z, b2x * b3y - b2y * b3x
    # R = [b1 b2 b3] to a quaternion (Shepperd's method, largest pivot first).
    tr = b1x + b2y + b3z
    if tr > 0.0:
        s = 2.0 * np.sqrt(tr + 1.0)
        w, qx, qy, qz = 0.25 * s, (b2z - b3y) / s, (b3x - b1z) / s, (b1y - b2x) / s
    elif b1x > b2y and b1x > b3z:
        s = 2.0 * np.sqrt(1.0 + b1x - b2y - b3z)
        w, qx, qy, qz = (b2z - b3y) / s, 0.25 * s, (b2x + b1y) / s, (b3x + b1z) / s
    elif b2y > b3z:
        s = 2.0 * np.sqrt(1.0 + b2y - b1x - b3z)
        w, qx, qy, qz = (b3x - b1z) / s, (b2x + b1y) / s, 0.25 * s, (b3y + b2z) / s
    else:
        s = 2.0 * np.sqrt(1.0 + b3z - b1x - b2y)
        w, qx, qy, qz = (b1y - b2x) / s, (b3x + b1z) / s, (b3y + b2z) / s, 0.25 * s
    if w < 0.0:
        w, qx, qy, qz = -w, -qx, -qy, -qz
    row[o], row[o + 1], row[o + 2], row[o + 3] = w, qx, qy, qz


@nb.njit(**_JIT)
def read_state(x: np.ndarray, p: np.ndarray, n: int, m: int, row: np.ndarray) -> None:
    """Write the state row (:mod:`multilift.envs.flight.state_row`'s layout) of a state vector.

    With the attitude lag, the quadrotors' attitudes and body rates; without, the zero-yaw
    attitudes of their thrust vectors and body rates 0.
    """
    (_, o_qp, o_qv, o_lp, _, _, _, o_thr, o_ten, _, _, _, o_att, _) = x_offsets(n, m)
    (_, r_qp, r_qv, r_qq, r_qw, r_lp, _, _, _, r_ten, r_thr, _) = state_row.row_offsets(n, m)
    lag = p[p_offsets(n, m)[12]] != 0.0
    row[0] = x[0]
    for c in range(3 * n):
        row[r_qp + c] = x[o_qp + c]
        row[r_qv + c] = x[o_qv + c]
        row[r_qw + c] = 0.0
        row[r_thr + c] = x[o_thr + c]
    for i in range(n):
        if lag:
            o = o_att + N_ATTITUDE * i
            for c in range(4):
                row[r_qq + 4 * i + c] = x[o + c]
            for c in range(3):
                row[r_qw + 3 * i + c] = x[o + 4 + c]
        else:
            thrust_axis_quat(x[o_thr + 3 * i], x[o_thr + 3 * i + 1], x[o_thr + 3 * i + 2],
                              row, r_qq + 4 * i)
    for c in range(13):  # load position, velocity, quaternion, body rate: same order
        row[r_lp + c] = x[o_lp + c]
    for j in range(m):
        row[r_ten + j] = x[o_ten + j]


@nb.njit(**_JIT)
def contact_flags(x: np.ndarray, p: np.ndarray, n: int, m: int) -> tuple[bool, bool, bool]:
    """Quadrotor-ground, quadrotor-quadrotor and load-ground contact of a state vector.

    The MuJoCo scene's crash geoms, by geometry: quadrotor hulls are spheres of
    ``quadrotor.radius``; the load a sphere of ``load.radius`` (point mass) or a box of
    half-sizes (radius, radius, thickness) (rigid body); the floor is z = 0.
    """
    (_, o_qp, _, o_lp, _, o_lq, _, _, _, _, _, _, _, _) = x_offsets(n, m)
    po = p_offsets(n, m)
    radius, load_radius, thickness = p[po[9]], p[po[10]], p[po[11]]
    quad_ground, quad_quad = False, False
    for i in range(n):
        quad_ground = quad_ground or x[o_qp + 3 * i + 2] < radius
        for k in range(i + 1, n):
            d2 = 0.0
            for a in range(3):
                d2 += (x[o_qp + 3 * i + a] - x[o_qp + 3 * k + a]) ** 2
            quad_quad = quad_quad or d2 < 4.0 * radius * radius
    if p[0] == 0.0:
        load_ground = x[o_lp + 2] < load_radius
    else:  # lowest corner of the box: z - sum_a |R_2a| half_a
        w, a, b, c = x[o_lq], x[o_lq + 1], x[o_lq + 2], x[o_lq + 3]
        r20, r21, r22 = 2 * (a * c - w * b), 2 * (b * c + w * a), 1 - 2 * (a * a + b * b)
        depth = (abs(r20) + abs(r21)) * load_radius + abs(r22) * thickness
        load_ground = x[o_lp + 2] < depth
    return quad_ground, quad_quad, load_ground
