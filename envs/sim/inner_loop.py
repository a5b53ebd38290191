"""Compiled per-substep work: onboard loops of every quadrotor, then ``mj_step``.

The whole substep loop of one control period runs in numba, calling MuJoCo's C
``mj_step`` through ctypes on the raw ``MjModel``/``MjData`` pointers, so an env step
costs one Python call however many substeps it holds. Per substep and quadrotor:

1. the action level gives a desired thrust vector f_d (world frame, N):
   ``thrust_vector``: f_d = command; ``acceleration``: f_d = m (u - g) - f_hat + f_bias;
   ``velocity``: u = k_R (v* - v) (Fly-Crane seed, eq. (6)), then as ``acceleration``.
   f_hat is the onboard momentum observer's estimate of the external force (cable
   pull, wind): r = K_o (m v - m v_0 - int (f + m g + r) dt) (first-order observer, as
   in the FPR seed's momentum-based wrench observer); f_bias is an additive low-level
   disturbance (Fly-Crane seed, eq. (32), f_ext/m_R).
2. f_d is clipped to the thrust cone (tilt <= max_tilt, f_min <= |f_d| <= f_bar).
3. ``rigid_body``: a geometric SO(3) attitude controller (Lee, Leok, McClamroch 2010)
   with yaw held at 0: R_d from b3 = f_d/|f_d|, e_R = vee(R_d^T R - R^T R_d)/2,
   tau = -k_R e_R - k_w w + w x J w, f = f_d . R e3, then the rotor thrusts
   A^{-1} [f, tau] clipped to [f_min/4, f_bar/4], the yaw torque scaled down first
   where it alone would exceed the rotor limits (yaw has the lowest priority, as in
   PX4's mixer). ``ideal_thrust``: f_d goes straight to the world-frame force actuators.
4. ``mj_step``.
"""

from __future__ import annotations

import os

import llvmlite.binding as llvm
import mujoco
import numba as nb
import numpy as np
from numba import types

LEVELS = ("thrust_vector", "acceleration", "velocity", "rotor")
LEVEL_CODE = {name: code for code, name in enumerate(LEVELS)}

# Rows of the per-quadrotor parameter table passed to the kernel.
P_MASS, P_FMIN, P_FMAX, P_TILT_COS, P_KVEL, P_KOBS, P_KR0, P_KR1, P_KR2 = range(9)
P_KW0, P_KW1, P_KW2, P_J0, P_J1, P_J2 = range(9, 15)
N_PARAMS = 15

# MuJoCo's C mj_step, resolved by symbol name so that numba can cache the kernels.
llvm.load_library_permanently(
    os.path.join(os.path.dirname(mujoco.__file__), f"libmujoco.so.{mujoco.__version__}")
)
_mj_step = types.ExternalFunction("mj_step", types.void(types.voidptr, types.voidptr))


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
        else:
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
def _quat_to_rot(q0: float, q1: float, q2: float, q3: float, R: np.ndarray) -> None:
    R[0, 0] = 1 - 2 * (q2 * q2 + q3 * q3)
    R[0, 1] = 2 * (q1 * q2 - q0 * q3)
    R[0, 2] = 2 * (q1 * q3 + q0 * q2)
    R[1, 0] = 2 * (q1 * q2 + q0 * q3)
    R[1, 1] = 1 - 2 * (q1 * q1 + q3 * q3)
    R[1, 2] = 2 * (q2 * q3 - q0 * q1)
    R[2, 0] = 2 * (q1 * q3 - q0 * q2)
    R[2, 1] = 2 * (q2 * q3 + q0 * q1)
    R[2, 2] = 1 - 2 * (q1 * q1 + q2 * q2)


@nb.njit(cache=True)
def attitude_rotor_thrusts(
    fd: np.ndarray, quat: np.ndarray, omega: np.ndarray, p: np.ndarray,
    mixer_inv: np.ndarray, out: np.ndarray,
) -> tuple[float, bool]:
    """Geometric attitude control and allocation for one quadrotor.

    Args:
        fd: Desired thrust vector, world frame (3,), N (already in the thrust cone).
        quat: Body orientation (4,), w x y z.
        omega: Body angular velocity, body frame (3,), rad/s.
        p: Parameter row (N_PARAMS,).
        mixer_inv: Inverse allocation matrix (4, 4).
        out: Rotor thrusts written here (4,), N.

    Returns:
        The total thrust f along the body z axis that the rotors apply (N, after the
        rotor limits) and whether a rotor saturated (yaw torque cut included).
    """
    R = np.empty((3, 3))
    _quat_to_rot(quat[0], quat[1], quat[2], quat[3], R)
    norm = np.sqrt(fd[0] ** 2 + fd[1] ** 2 + fd[2] ** 2)
    b3 = fd / norm if norm > 1e-9 else np.array([0.0, 0.0, 1.0])
    # b2 = b3 x b1c with b1c = e_x (yaw 0); singular only for a horizontal thrust,
    # which the tilt limit excludes.
    b2 = np.array([0.0, b3[2], -b3[1]])
    b2 /= np.sqrt(b2[1] ** 2 + b2[2] ** 2)
    b1 = np.array(
        [b2[1] * b3[2] - b2[2] * b3[1], b2[2] * b3[0] - b2[0] * b3[2],
         b2[0] * b3[1] - b2[1] * b3[0]]
    )
    Rd = np.empty((3, 3))
    for a in range(3):
        Rd[a, 0] = b1[a]
        Rd[a, 1] = b2[a]
        Rd[a, 2] = b3[a]
    E = Rd.T @ R - R.T @ Rd
    e_r = 0.5 * np.array([E[2, 1], E[0, 2], E[1, 0]])
    wrench = np.empty(4)
    wrench[0] = fd[0] * R[0, 2] + fd[1] * R[1, 2] + fd[2] * R[2, 2]
    jw = np.array([p[P_J0] * omega[0], p[P_J1] * omega[1], p[P_J2] * omega[2]])
    gyro = np.array(
        [omega[1] * jw[2] - omega[2] * jw[1], omega[2] * jw[0] - omega[0] * jw[2],
         omega[0] * jw[1] - omega[1] * jw[0]]
    )
    for a in range(3):
        wrench[1 + a] = -p[P_KR0 + a] * e_r[a] - p[P_KW0 + a] * omega[a] + gyro[a]
    if wrench[0] < 0.0:
        wrench[0] = 0.0
    sat = False
    lo = p[P_FMIN] / 4.0
    hi = p[P_FMAX] / 4.0
    # Yaw has the lowest priority (as PX4's mixer): thrust and roll/pitch torques first,
    # then as much of the yaw torque as the rotor limits leave room for.
    base = np.empty(4)
    yaw = np.empty(4)
    yaw_scale = 1.0
    for k in range(4):
        v = 0.0
        for c in range(3):
            v += mixer_inv[k, c] * wrench[c]
        base[k] = v
        yaw[k] = mixer_inv[k, 3] * wrench[3]
        if lo <= v <= hi:
            if v + yaw[k] > hi:
                yaw_scale = min(yaw_scale, (hi - v) / yaw[k])
            elif v + yaw[k] < lo:
                yaw_scale = min(yaw_scale, (lo - v) / yaw[k])
    if yaw_scale < 1.0:
        sat = True
    total = 0.0
    for k in range(4):
        v = base[k] + yaw_scale * yaw[k]
        if v < lo:
            v = lo
            sat = True
        elif v > hi:
            v = hi
            sat = True
        out[k] = v
        total += v
    return total, sat


@nb.njit(cache=True)
def run_substeps(
    model_ptr: int, data_ptr: int, n_substeps: int, level: int, rigid: bool,
    command: np.ndarray, bias: np.ndarray, params: np.ndarray, mixer_inv: np.ndarray,
    adr: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray,
    observer: np.ndarray, dt: float, gravity: float, saturated: np.ndarray,
) -> None:
    """Run ``n_substeps`` physics steps with the onboard loops of every quadrotor.

    Args:
        model_ptr: ``MjModel._address``.
        data_ptr: ``MjData._address``.
        n_substeps: Physics steps to run.
        level: Action level code (:data:`LEVEL_CODE`).
        rigid: True for ``rigid_body``, False for ``ideal_thrust``.
        command: Physical command (n, 3), or (n, 4) rotor thrusts for ``rotor``.
        bias: Additive low-level disturbance force (n, 3), N.
        params: Per-quadrotor parameters (n, N_PARAMS).
        mixer_inv: Inverse allocation matrix (4, 4).
        adr: Per-quadrotor addresses (n, 3): qpos, qvel and ctrl start.
        qpos: ``MjData.qpos`` (a view; written by mj_step).
        qvel: ``MjData.qvel``.
        ctrl: ``MjData.ctrl`` (written here).
        observer: Momentum-observer state (n, 9): m v_0, integral, estimate r.
        dt: Physics timestep, s.
        gravity: Gravity magnitude, m/s^2.
        saturated: Per-quadrotor flags (n,), set when any limit clipped a command.
    """
    n = command.shape[0]
    fd = np.empty(3)
    rotors = np.empty(4)
    for _ in range(n_substeps):
        for i in range(n):
            p = params[i]
            qa, va, ca = adr[i, 0], adr[i, 1], adr[i, 2]
            mass = p[P_MASS]
            if level == 3:  # rotor thrusts, straight to the actuators
                for k in range(4):
                    v = command[i, k]
                    lo, hi = p[P_FMIN] / 4.0, p[P_FMAX] / 4.0
                    if v < lo or v > hi:
                        saturated[i] = True
                        v = min(max(v, lo), hi)
                    ctrl[ca + k] = v
                continue
            if level == 0:
                for a in range(3):
                    fd[a] = command[i, a]
            else:
                for a in range(3):
                    u = command[i, a]
                    if level == 2:
                        u = p[P_KVEL] * (command[i, a] - qvel[va + a])
                    fd[a] = mass * u - observer[i, 6 + a] + bias[i, a]
                fd[2] += mass * gravity
            if _clip_thrust(fd, p[P_FMIN], p[P_FMAX], p[P_TILT_COS]):
                saturated[i] = True
            if rigid:
                f, sat = attitude_rotor_thrusts(
                    fd, qpos[qa + 3: qa + 7], qvel[va + 3: va + 6], p, mixer_inv, rotors
                )
                if sat:
                    saturated[i] = True
                for k in range(4):
                    ctrl[ca + k] = rotors[k]
                # Applied force along the body z axis, for the observer.
                q0, q1, q2, q3 = qpos[qa + 3], qpos[qa + 4], qpos[qa + 5], qpos[qa + 6]
                fd[0] = f * 2 * (q1 * q3 + q0 * q2)
                fd[1] = f * 2 * (q2 * q3 - q0 * q1)
                fd[2] = f * (1 - 2 * (q1 * q1 + q2 * q2))
            else:
                for a in range(3):
                    ctrl[ca + a] = fd[a]
            kobs = p[P_KOBS]
            if kobs > 0.0:
                # Momentum observer: r = K_o (m v - m v_0 - int(f + m g + r) dt).
                observer[i, 5] -= mass * gravity * dt
                for a in range(3):
                    observer[i, 3 + a] += (fd[a] + observer[i, 6 + a]) * dt
                    observer[i, 6 + a] = kobs * (
                        mass * qvel[va + a] - observer[i, a] - observer[i, 3 + a]
                    )
        _mj_step(model_ptr, data_ptr)
