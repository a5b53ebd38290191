"""Onboard flight control of every quadrotor at the physics rate (numba, numpy only).

These compiled functions are shared by both physics backends: MuJoCo's substep loop
(:func:`multilift.envs.sim.onboard.run_substeps`, which calls ``mj_step`` after them) and
the analytic taut-cable model (:mod:`multilift.envs.analytic.period`). They import
neither MuJoCo nor its C API. Per physics step and quadrotor (:func:`onboard_step`):

1. the action level gives a desired thrust vector f_d (world frame, N):
   ``thrust_vector``: f_d = command; ``acceleration``: f_d = m (u - g) - f_hat + f_bias;
   ``velocity``: u = k_R (v* - v) (Fly-Crane paper, eq. (6)), then as ``acceleration``;
   ``velocity`` with a yaw-rate command (bearing formations, 4 numbers: v* and r*) as
   ``velocity``, the heading then tracked as a rate (step 3).
   f_hat is the onboard momentum observer's estimate of the external force (cable
   pull, wind): r = K_o (m v - m v_0 - int (f + m g + r) dt) (first-order observer, as
   in the FPR paper's momentum-based wrench observer); f_bias is an additive low-level
   disturbance (Fly-Crane paper, eq. (32), f_ext/m_R).
2. f_d is clipped to the thrust cone (tilt <= max_tilt, f_min <= |f_d| <= f_bar).
3. ``rigid_body``: a geometric SO(3) attitude controller (Lee, Leok, McClamroch 2010)
   with yaw held at 0: R_d from b3 = f_d/|f_d|, e_R = vee(R_d^T R - R^T R_d)/2,
   tau = -k_att_p e_R - k_att_d w + w x J w (attitude gains, not the velocity gain k_R);
   with a yaw-rate command r*, R_d keeps the present heading (b2 from b3 x r1, so e_R has
   no yaw part) and the yaw damping acts on w_z - r* (a rate loop on yaw, as a PX4 rate
   setpoint; w_z equals the yaw rate up to the tilt),
   f = f_d . R e3, then the rotor thrusts
   A^{-1} [f, tau] clipped to [f_min/4, f_bar/4], the yaw torque scaled down first
   where it alone would exceed the rotor limits (yaw has the lowest priority, as in
   PX4's mixer). ``ideal_thrust``: f_d goes straight to the world-frame force actuators.
   The analytic backend's ``attitude_lag`` quadrotors run the ``rigid_body`` branch on
   their own attitude state (:mod:`multilift.envs.analytic.dynamics`).

A quadrotor on a free joint is read from ``qpos``/``qvel``; one on a ball joint (the
FPR's legs) from its onboard sensors in ``sensordata`` (:func:`state_source`).
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import NDArray

from multilift.configs.schema import QuadrotorConfig
from multilift.envs.models.rotations import quat_to_rot

LEVELS = ("thrust_vector", "acceleration", "velocity", "rotor")
LEVEL_CODE = {name: code for code, name in enumerate(LEVELS)}
#: Code of the ``velocity`` level with a yaw-rate command (command rows v*, r*: 4 numbers).
VELOCITY_YAW_RATE = len(LEVELS)

# Rows of the per-quadrotor parameter table passed to the kernel.
# P_ATT_KP*/P_ATT_KD*: the attitude loop's proportional gain on e_R (N m) and derivative
# gain on the body rate (N m s) per body axis (not the Fly-Crane velocity gain k_R).
P_MASS, P_FMIN, P_FMAX, P_TILT_COS, P_KVEL, P_KOBS = range(6)
P_ATT_KP0, P_ATT_KP1, P_ATT_KP2 = range(6, 9)
P_ATT_KD0, P_ATT_KD1, P_ATT_KD2, P_J0, P_J1, P_J2, P_AMAX = range(9, 16)
N_PARAMS = 16


def quadrotor_params(q: QuadrotorConfig, n: int) -> NDArray[np.float64]:
    """The onboard loops' parameter table (n, :data:`N_PARAMS`) of n copies of ``q``.

    Mass, thrust limits, tilt, the velocity and observer gains, and the attitude gains
    k_att_p = J w^2, k_att_d = 2 zeta w J (a second-order attitude error response).
    """
    p = np.zeros((n, N_PARAMS))
    inertia = np.array(q.inertia)
    w, zeta = q.attitude_frequency, q.attitude_damping
    p[:, P_MASS] = q.mass
    p[:, P_FMIN] = q.min_thrust
    p[:, P_FMAX] = q.max_thrust
    p[:, P_TILT_COS] = np.cos(np.deg2rad(q.max_tilt_deg))
    p[:, P_KVEL] = q.velocity_gain
    p[:, P_KOBS] = q.observer_gain
    p[:, P_AMAX] = q.max_acceleration
    p[:, P_ATT_KP0: P_ATT_KP0 + 3] = inertia * w**2
    p[:, P_ATT_KD0: P_ATT_KD0 + 3] = 2.0 * zeta * w * inertia
    p[:, P_J0: P_J0 + 3] = inertia
    return p


@nb.njit(cache=True, inline="always")
def _clip_thrust(fd: np.ndarray, fmin: float, fmax: float, tilt_cos: float) -> bool:
    """Clip fd in place to the thrust cone; return True if it was changed."""
    sat = False
    norm = np.sqrt(fd[0] ** 2 + fd[1] ** 2 + fd[2] ** 2)
    # Tilt: keep f_z >= |f| cos(max_tilt) by shrinking the horizontal part.
    horiz = np.sqrt(fd[0] ** 2 + fd[1] ** 2)
    if fd[2] < norm * tilt_cos:
        sat = True
        tilt_sin = np.sqrt(1.0 - tilt_cos**2)
        if fd[2] <= 0.0:
            fd[2] = max(fmin, 1e-6) * tilt_cos
        horiz_max = fd[2] * tilt_sin / tilt_cos
        if horiz > 0.0:
            scale = horiz_max / horiz
            fd[0] *= scale
            fd[1] *= scale
        norm = np.sqrt(fd[0] ** 2 + fd[1] ** 2 + fd[2] ** 2)
    if norm > fmax:
        sat = True
        for a in range(3):
            fd[a] *= fmax / norm
    elif norm < fmin:
        sat = True
        if norm > 1e-9:
            for a in range(3):
                fd[a] *= fmin / norm
        else:
            fd[2] = fmin
    return sat


@nb.njit(cache=True, inline="always")
def attitude_rotor_thrusts(
    fd: np.ndarray, quat: np.ndarray, qa: int, rates: np.ndarray, wa: int, p: np.ndarray,
    mixer_inv: np.ndarray, ctrl: np.ndarray, ca: int, rot: np.ndarray,
    hold_heading: bool = False, yaw_rate: float = 0.0,
) -> tuple[float, bool]:
    """Geometric attitude control and rotor allocation for one quadrotor (no heap allocation).

    Args:
        fd: Desired thrust vector, world frame (3,), N (already in the thrust cone).
        quat: Array holding the body's world quaternion (w x y z) at ``qa`` (``qpos``, or
            ``sensordata`` for a ball-mounted quadrotor).
        qa: Its address there.
        rates: Array holding the body-frame angular velocity at ``wa`` (``qvel`` or
            ``sensordata``).
        wa: Its address there.
        p: Parameter row (N_PARAMS,).
        mixer_inv: Inverse allocation matrix (4, 4).
        ctrl: ``MjData.ctrl``; the four rotor thrusts (N) are written at ``ca``.
        ca: ctrl address of rotor 0.
        rot: (3, 3) scratch array for the body rotation.
        hold_heading: Keep the present heading in R_d (rate control of yaw) instead of
            yaw 0.
        yaw_rate: Commanded yaw rate r* (rad/s) of the yaw damping, with ``hold_heading``.

    Returns:
        The total thrust the rotors apply (N, after the rotor limits) and whether a
        rotor saturated (yaw torque cut included).
    """
    # Columns r1, r2, r3 of the body rotation R.
    quat_to_rot(quat[qa], quat[qa + 1], quat[qa + 2], quat[qa + 3], rot)
    r1x, r1y, r1z = rot[0, 0], rot[1, 0], rot[2, 0]
    r2x, r2y, r2z = rot[0, 1], rot[1, 1], rot[2, 1]
    r3x, r3y, r3z = rot[0, 2], rot[1, 2], rot[2, 2]
    norm = np.sqrt(fd[0] ** 2 + fd[1] ** 2 + fd[2] ** 2)
    if norm > 1e-9:
        b3x, b3y, b3z = fd[0] / norm, fd[1] / norm, fd[2] / norm
    else:
        b3x, b3y, b3z = 0.0, 0.0, 1.0
    if hold_heading:
        # b2 = b3 x r1 / |.|: the present heading (r1 is never along b3 within the tilt
        # limit, as r3 stays near b3).
        b2x, b2y, b2z = b3y * r1z - b3z * r1y, b3z * r1x - b3x * r1z, b3x * r1y - b3y * r1x
        inv = 1.0 / np.sqrt(b2x * b2x + b2y * b2y + b2z * b2z)
        b2x, b2y, b2z = b2x * inv, b2y * inv, b2z * inv
    else:
        # b2 = b3 x e_x / |.| (yaw 0): singular only for a horizontal thrust, which the tilt
        # limit excludes.
        inv = 1.0 / np.sqrt(b3z * b3z + b3y * b3y)
        b2x, b2y, b2z = 0.0, b3z * inv, -b3y * inv
    # b1 = b2 x b3.
    b1x, b1y, b1z = b2y * b3z - b2z * b3y, b2z * b3x - b2x * b3z, b2x * b3y - b2y * b3x
    # e_R = vee(R_d^T R - R^T R_d) / 2 with (R_d^T R)_ab = b_a . r_b.
    e0 = 0.5 * ((b3x * r2x + b3y * r2y + b3z * r2z) - (b2x * r3x + b2y * r3y + b2z * r3z))
    e1 = 0.5 * ((b1x * r3x + b1y * r3y + b1z * r3z) - (b3x * r1x + b3y * r1y + b3z * r1z))
    e2 = 0.5 * ((b2x * r1x + b2y * r1y + b2z * r1z) - (b1x * r2x + b1y * r2y + b1z * r2z))
    w0, w1, w2 = rates[wa], rates[wa + 1], rates[wa + 2]
    jw0, jw1, jw2 = p[P_J0] * w0, p[P_J1] * w1, p[P_J2] * w2
    thrust = max(fd[0] * r3x + fd[1] * r3y + fd[2] * r3z, 0.0)
    tau0 = -p[P_ATT_KP0] * e0 - p[P_ATT_KD0] * w0 + (w1 * jw2 - w2 * jw1)
    tau1 = -p[P_ATT_KP1] * e1 - p[P_ATT_KD1] * w1 + (w2 * jw0 - w0 * jw2)
    tau2 = -p[P_ATT_KP2] * e2 - p[P_ATT_KD2] * (w2 - yaw_rate) + (w0 * jw1 - w1 * jw0)
    lo = p[P_FMIN] / 4.0
    hi = p[P_FMAX] / 4.0
    # Yaw has the lowest priority (as PX4's mixer): thrust and roll/pitch torques first,
    # then as much of the yaw torque as the rotor limits leave room for.
    yaw_scale = 1.0
    for k in range(4):
        base = mixer_inv[k, 0] * thrust + mixer_inv[k, 1] * tau0 + mixer_inv[k, 2] * tau1
        yaw = mixer_inv[k, 3] * tau2
        if lo <= base <= hi:
            if base + yaw > hi:
                yaw_scale = min(yaw_scale, (hi - base) / yaw)
            elif base + yaw < lo:
                yaw_scale = min(yaw_scale, (lo - base) / yaw)
    sat = yaw_scale < 1.0
    total = 0.0
    for k in range(4):
        v = (mixer_inv[k, 0] * thrust + mixer_inv[k, 1] * tau0 + mixer_inv[k, 2] * tau1
             + yaw_scale * mixer_inv[k, 3] * tau2)
        if v < lo:
            v = lo
            sat = True
        elif v > hi:
            v = hi
            sat = True
        ctrl[ca + k] = v
        total += v
    # The applied force along r3, for the observer.
    fd[0], fd[1], fd[2] = total * r3x, total * r3y, total * r3z
    return total, sat


@nb.njit(cache=True, inline="always")
def state_source(
    i: int, adr: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, sensordata: np.ndarray,
    sens: np.ndarray,
) -> tuple[np.ndarray, int, np.ndarray, int, int]:
    """Where quadrotor i's state lives: its free joint, or its onboard sensors (ball joint).

    Returns the array and address of its world quaternion, the array holding its world
    linear velocity and body rates, and their addresses.
    """
    if sens[i, 0] >= 0:
        return sensordata, sens[i, 1], sensordata, sens[i, 2], sens[i, 3]
    return qpos, adr[i, 0] + 3, qvel, adr[i, 1], adr[i, 1] + 3


@nb.njit(cache=True, inline="always")
def onboard_step(
    i: int, level: int, rigid: bool, command: np.ndarray, bias: np.ndarray,
    params: np.ndarray, mixer_inv: np.ndarray, adr: np.ndarray, qpos: np.ndarray,
    qvel: np.ndarray, ctrl: np.ndarray, observer: np.ndarray, dt: float, gravity: float,
    saturated: np.ndarray, fd: np.ndarray, rot: np.ndarray, sensordata: np.ndarray,
    sens: np.ndarray,
) -> None:
    """One physics step of quadrotor i's onboard loops: writes its ``ctrl`` entries.

    ``fd`` (3,) and ``rot`` (3, 3) are scratch arrays. Arguments are those of
    :func:`multilift.envs.sim.onboard.run_substeps`.
    """
    p = params[i]
    ca = adr[i, 2]
    quat, q_at, vel, v_at, w_at = state_source(i, adr, qpos, qvel, sensordata, sens)
    mass = p[P_MASS]
    if level == 3:  # rotor thrusts, straight to the actuators
        lo, hi = p[P_FMIN] / 4.0, p[P_FMAX] / 4.0
        for k in range(4):
            v = command[i, k]
            if v < lo or v > hi:
                saturated[i] = True
                v = min(max(v, lo), hi)
            ctrl[ca + k] = v
        return
    for a in range(3):
        if level == 0:
            fd[a] = command[i, a]
        else:
            u = command[i, a]
            if level == 2 or level == VELOCITY_YAW_RATE:
                u = p[P_KVEL] * (command[i, a] - vel[v_at + a])  # Fly-Crane paper, eq. (6)
            elif abs(u) > p[P_AMAX]:  # the acceleration level's documented range
                u = p[P_AMAX] if u > 0 else -p[P_AMAX]
                saturated[i] = True
            fd[a] = mass * u - observer[i, 6 + a] + bias[i, a]
    if level != 0:
        fd[2] += mass * gravity
    if _clip_thrust(fd, p[P_FMIN], p[P_FMAX], p[P_TILT_COS]):
        saturated[i] = True
    if rigid:
        yaw_cmd = level == VELOCITY_YAW_RATE
        _, sat = attitude_rotor_thrusts(fd, quat, q_at, vel, w_at, p, mixer_inv, ctrl, ca, rot,
                                        yaw_cmd, command[i, 3] if yaw_cmd else 0.0)
        if sat:
            saturated[i] = True
    else:
        for a in range(3):
            ctrl[ca + a] = fd[a]
    _observe_momentum(observer[i], p, fd, vel, v_at, dt, gravity)


@nb.njit(cache=True, inline="always")
def _observe_momentum(obs: np.ndarray, p: np.ndarray, fd: np.ndarray, vel: np.ndarray,
                      v_at: int, dt: float, gravity: float) -> None:
    """Momentum observer of one quadrotor: r = K_o (m v - m v_0 - int(f + m g + r) dt).

    ``obs`` (9,) holds m v_0, the integral and the estimate r; fd is the applied thrust,
    the world linear velocity is ``vel[v_at: v_at + 3]``.
    """
    kobs, mass = p[P_KOBS], p[P_MASS]
    if kobs > 0.0:
        obs[5] -= mass * gravity * dt
        for a in range(3):
            obs[3 + a] += (fd[a] + obs[6 + a]) * dt
            obs[6 + a] = kobs * (mass * vel[v_at + a] - obs[a] - obs[3 + a])
