"""Compiled closed forms of the systems' controller coordinates, one copy at a time.

The models' numpy API (:meth:`ACTSModel.state_from_positions`,
:meth:`FlyCraneModel.configuration_and_rates`) and the env's compiled step kernel both
call these functions, so the coordinates a controller computes and the ones in an
observation come from one implementation. They work on one copy, write into the
given output arrays and allocate nothing; the ``*_rows`` wrappers loop over a batch.
No MuJoCo here: numba compiles plain arithmetic on arrays.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from multilift.envs.models import JIT as _JIT

#: Below this, sin(theta_i) of an ACTS cable is singular (phi_i undefined).
SINGULAR_TOL = 1e-9


@nb.njit(inline="always", **_JIT)
def acts_coordinates(
    quad_pos: np.ndarray, quad_vel: np.ndarray, load_pos: np.ndarray, load_vel: np.ndarray,
    q: np.ndarray, q_dot: np.ndarray,
) -> bool:
    """ACTS X = [x_p, C] (9,) and X_dot from positions (ACTS paper, Geometric Modelling).

    phi_i = atan2(r_y, r_x), theta_i = atan2(|r_xy|, r_z) with r_i = x_i - x_p; the rates
    solve the DKM1 row xdot_i - xdot_p = l_i udot_i with the measured l_i = |r_i|:
    phi_dot = (r_x v_y - r_y v_x) / h^2, theta_dot = (r_z (r_x v_x + r_y v_y) / h - h v_z)
    / l^2, h = |r_xy|, v_i = xdot_i - xdot_p.

    Args:
        quad_pos: Quadrotor positions (3, 3), m.
        quad_vel: Quadrotor velocities (3, 3), m/s.
        load_pos: Load position (3,), m.
        load_vel: Load velocity (3,), m/s.
        q: Output X (9,), m and rad.
        q_dot: Output X_dot (9,), m/s and rad/s.

    Returns:
        False if a cable is vertical (sin(theta_i) = 0: phi_i and J undefined).
    """
    ok = True
    for a in range(3):
        q[a] = load_pos[a]
        q_dot[a] = load_vel[a]
    for i in range(quad_pos.shape[0]):
        rx, ry, rz = (quad_pos[i, 0] - load_pos[0], quad_pos[i, 1] - load_pos[1],
                      quad_pos[i, 2] - load_pos[2])
        vx, vy, vz = (quad_vel[i, 0] - load_vel[0], quad_vel[i, 1] - load_vel[1],
                      quad_vel[i, 2] - load_vel[2])
        ok = _cable_angles(rx, ry, rz, vx, vy, vz, q, q_dot, 3 + 2 * i) and ok
    return ok


@nb.njit(inline="always", **_JIT)
def _cable_angles(rx: float, ry: float, rz: float, vx: float, vy: float, vz: float,
                  q: np.ndarray, q_dot: np.ndarray, o: int) -> bool:
    """Cable angles (phi, theta) of r = x_i - anchor into q[o: o + 2], rates into q_dot.

    v = r_dot. False if the cable is vertical (sin(theta) = 0: phi undefined).
    """
    horiz2 = rx * rx + ry * ry
    dist2 = horiz2 + rz * rz
    horiz = np.sqrt(horiz2)
    q[o] = np.arctan2(ry, rx)
    q[o + 1] = np.arctan2(horiz, rz)
    q_dot[o] = (rx * vy - ry * vx) / horiz2
    q_dot[o + 1] = (rz * (rx * vx + ry * vy) / horiz - horiz * vz) / dist2
    return not horiz < SINGULAR_TOL * np.sqrt(dist2)


@nb.njit(inline="always", **_JIT)
def flycrane_coordinates(
    quad_pos: np.ndarray, quad_vel: np.ndarray, load_pos: np.ndarray, load_vel: np.ndarray,
    rot: np.ndarray, omega: np.ndarray, base: np.ndarray, normals: np.ndarray,
    q: np.ndarray, q_dot: np.ndarray,
) -> bool:
    """Fly-Crane q = [p_L, eta_L, alpha] (9,) and q_dot, the inverse of eq. (2).

    eta_L are the ZYX Euler angles of R_L; alpha_k = atan2(up, across) of the quadrotor
    in the load frame relative to its anchor B_i (``across`` along n_k, ``up`` along
    z_L); alpha_dot from d/dt R^T r = R^T r_dot - w x R^T r; eta_dot from the body
    angular velocity through the ZYX rate map.

    Args:
        quad_pos: Quadrotor positions (3, 3), m, world frame.
        quad_vel: Quadrotor velocities (3, 3), m/s.
        load_pos: Load position (3,), m.
        load_vel: Load velocity (3,), m/s.
        rot: Load rotation (3, 3), load frame to world.
        omega: Load angular velocity (3,), rad/s, load frame.
        base: Anchor B_i of each pair (3, 3), m, load frame.
        normals: The pairs' n_k (3, 3), load frame.
        q: Output q (9,), m and rad.
        q_dot: Output q_dot (9,), m/s and rad/s.

    Returns:
        False if a quadrotor lies on the line of its anchors (alpha undefined).
    """
    ok = True
    wx, wy, wz = omega[0], omega[1], omega[2]
    for k in range(3):
        rw0 = quad_pos[k, 0] - load_pos[0]
        rw1 = quad_pos[k, 1] - load_pos[1]
        rw2 = quad_pos[k, 2] - load_pos[2]
        vw0 = quad_vel[k, 0] - load_vel[0]
        vw1 = quad_vel[k, 1] - load_vel[1]
        vw2 = quad_vel[k, 2] - load_vel[2]
        # R^T r and R^T v.
        b0 = rot[0, 0] * rw0 + rot[1, 0] * rw1 + rot[2, 0] * rw2
        b1 = rot[0, 1] * rw0 + rot[1, 1] * rw1 + rot[2, 1] * rw2
        b2 = rot[0, 2] * rw0 + rot[1, 2] * rw1 + rot[2, 2] * rw2
        d0 = rot[0, 0] * vw0 + rot[1, 0] * vw1 + rot[2, 0] * vw2 - (wy * b2 - wz * b1)
        d1 = rot[0, 1] * vw0 + rot[1, 1] * vw1 + rot[2, 1] * vw2 - (wz * b0 - wx * b2)
        d2 = rot[0, 2] * vw0 + rot[1, 2] * vw1 + rot[2, 2] * vw2 - (wx * b1 - wy * b0)
        across = ((b0 - base[k, 0]) * normals[k, 0] + (b1 - base[k, 1]) * normals[k, 1]
                  + (b2 - base[k, 2]) * normals[k, 2])
        up = b2 - base[k, 2]
        across_dot = d0 * normals[k, 0] + d1 * normals[k, 1] + d2 * normals[k, 2]
        radius2 = across * across + up * up
        if radius2 <= 0.0:
            ok = False
        q[6 + k] = np.arctan2(up, across)
        q_dot[6 + k] = (across * d2 - up * across_dot) / radius2
    _load_pose(load_pos, load_vel, rot, omega, q, q_dot)
    return ok


@nb.njit(inline="always", **_JIT)
def _load_pose(load_pos: np.ndarray, load_vel: np.ndarray, rot: np.ndarray,
               omega: np.ndarray, q: np.ndarray, q_dot: np.ndarray) -> None:
    """q[:6] = [p_L, eta_L] (ZYX Euler angles of R_L) and their rates from omega (body)."""
    wx, wy, wz = omega[0], omega[1], omega[2]
    phi = np.arctan2(rot[2, 1], rot[2, 2])
    theta = np.arctan2(-rot[2, 0], np.hypot(rot[0, 0], rot[1, 0]))
    psi = np.arctan2(rot[1, 0], rot[0, 0])
    sp, cp = np.sin(phi), np.cos(phi)
    yz = wy * sp + wz * cp
    for a in range(3):
        q[a] = load_pos[a]
        q_dot[a] = load_vel[a]
    q[3], q[4], q[5] = phi, theta, psi
    q_dot[3] = wx + yz * np.tan(theta)
    q_dot[4] = wy * cp - wz * sp
    q_dot[5] = yz / np.cos(theta)


@nb.njit(inline="always", **_JIT)
def plate_coordinates(
    quad_pos: np.ndarray, quad_vel: np.ndarray, load_pos: np.ndarray, load_vel: np.ndarray,
    rot: np.ndarray, omega: np.ndarray, anchors: np.ndarray, q: np.ndarray,
    q_dot: np.ndarray,
) -> bool:
    """Plate team q = [p_L, eta_L, phi_1, theta_1, ..., theta_n] (6 + 2n,) and q_dot.

    One cable per quadrotor from anchor b_i: the ACTS paper's cable angles of
    r_i = x_i - p_L - R b_i (world frame, as :func:`acts_coordinates`), with
    r_dot_i = xdot_i - v_L - R (omega x b_i); eta_L and its rates as
    :func:`flycrane_coordinates`.

    Args:
        quad_pos: Quadrotor positions (n, 3), m, world frame.
        quad_vel: Quadrotor velocities (n, 3), m/s.
        load_pos: Load position (3,), m.
        load_vel: Load velocity (3,), m/s.
        rot: Load rotation (3, 3), load frame to world.
        omega: Load angular velocity (3,), rad/s, load frame.
        anchors: Anchor b_i of each cable (n, 3) or more rows (the first n used), m,
            load frame.
        q: Output q (6 + 2n,), m and rad.
        q_dot: Output q_dot (6 + 2n,), m/s and rad/s.

    Returns:
        False if a cable is vertical (phi_i undefined).
    """
    ok = True
    wx, wy, wz = omega[0], omega[1], omega[2]
    for i in range(quad_pos.shape[0]):
        b0, b1, b2 = anchors[i, 0], anchors[i, 1], anchors[i, 2]
        c0, c1, c2 = wy * b2 - wz * b1, wz * b0 - wx * b2, wx * b1 - wy * b0  # omega x b
        r = np.empty(3)
        v = np.empty(3)
        for a in range(3):
            r[a] = (quad_pos[i, a] - load_pos[a]
                    - (rot[a, 0] * b0 + rot[a, 1] * b1 + rot[a, 2] * b2))
            v[a] = (quad_vel[i, a] - load_vel[a]
                    - (rot[a, 0] * c0 + rot[a, 1] * c1 + rot[a, 2] * c2))
        ok = _cable_angles(r[0], r[1], r[2], v[0], v[1], v[2], q, q_dot, 6 + 2 * i) and ok
    _load_pose(load_pos, load_vel, rot, omega, q, q_dot)
    return ok


@nb.njit(**_JIT)
def acts_coordinates_rows(
    quad_pos: np.ndarray, quad_vel: np.ndarray, load_pos: np.ndarray, load_vel: np.ndarray,
    q: np.ndarray, q_dot: np.ndarray,
) -> int:
    """:func:`acts_coordinates` over B rows ((B, 3, 3), (B, 3) in; (B, 9) out).

    Returns the first row with a vertical cable, or -1.
    """
    bad = -1
    for b in range(quad_pos.shape[0]):
        if not acts_coordinates(quad_pos[b], quad_vel[b], load_pos[b], load_vel[b], q[b],
                                q_dot[b]) and bad < 0:
            bad = b
    return bad


@nb.njit(**_JIT)
def plate_coordinates_rows(
    quad_pos: np.ndarray, quad_vel: np.ndarray, load_pos: np.ndarray, load_vel: np.ndarray,
    rot: np.ndarray, omega: np.ndarray, anchors: np.ndarray, q: np.ndarray,
    q_dot: np.ndarray,
) -> int:
    """:func:`plate_coordinates` over B rows; returns the first singular row or -1."""
    bad = -1
    for b in range(quad_pos.shape[0]):
        if not plate_coordinates(quad_pos[b], quad_vel[b], load_pos[b], load_vel[b], rot[b],
                                 omega[b], anchors, q[b], q_dot[b]) and bad < 0:
            bad = b
    return bad


@nb.njit(**_JIT)
def flycrane_coordinates_rows(
    quad_pos: np.ndarray, quad_vel: np.ndarray, load_pos: np.ndarray, load_vel: np.ndarray,
    rot: np.ndarray, omega: np.ndarray, base: np.ndarray, normals: np.ndarray,
    q: np.ndarray, q_dot: np.ndarray,
) -> int:
    """:func:`flycrane_coordinates` over B rows; returns the first singular row or -1."""
    bad = -1
    for b in range(quad_pos.shape[0]):
        if not flycrane_coordinates(quad_pos[b], quad_vel[b], load_pos[b], load_vel[b],
                                    rot[b], omega[b], base, normals, q[b], q_dot[b]) and bad < 0:
            bad = b
    return bad


@nb.njit(inline="always", **_JIT)
def acts_dynamics_terms(
    X: np.ndarray, X_dot: np.ndarray, external_force: np.ndarray, quad_mass: np.ndarray,
    lengths: np.ndarray, load_mass: float, gravity: float, D: np.ndarray, G: np.ndarray,
) -> bool:
    """ACTS inverse dynamic model f = D Xddot + G_total, one copy (ACTS paper, IDM).

    The closed form of :meth:`~multilift.envs.models.acts.ACTSModel.dynamics_terms`:
    D = M_Q J^{-1} + T_xddp and G_total = M_Q (c - [g; g; g]) - T_g, with the rows of
    W^{-1} = [u_1 u_2 u_3]^{-1} the cross products (u_j x u_k) / det W.

    Args:
        X: State [x_p, C] (9,), m and rad.
        X_dot: State rate (9,), m/s and rad/s.
        external_force: External force w_e on the load (3,), N.
        quad_mass: Quadrotor masses (3,), kg.
        lengths: Cable lengths (3,), m.
        load_mass: Load mass, kg.
        gravity: Gravity magnitude, m/s^2 (along -z).
        D: Output D (9, 9), kg (kg m on the angle columns).
        G: Output G_total (9,), N.

    Returns:
        False if the cables are coplanar (|det W| < SINGULAR_TOL; D and G not written).
    """
    u = np.empty((3, 3))
    u_phi = np.empty((3, 3))
    u_theta = np.empty((3, 3))
    acc = np.empty((3, 3))  # the velocity term of l_i uddot_i, without l_i
    for i in range(3):
        phi, theta = X[3 + 2 * i], X[4 + 2 * i]
        cp, sp, ct, st = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
        pd, td = X_dot[3 + 2 * i], X_dot[4 + 2 * i]
        u[i, 0], u[i, 1], u[i, 2] = cp * st, sp * st, ct
        u_phi[i, 0], u_phi[i, 1], u_phi[i, 2] = -sp * st, cp * st, 0.0
        u_theta[i, 0], u_theta[i, 1], u_theta[i, 2] = cp * ct, sp * ct, -st
        # d2u/dphi2 = [-cp st, -sp st, 0], d2u/dtheta2 = [-cp st, -sp st, -ct],
        # d2u/dphi dtheta = [-sp ct, cp ct, 0].
        acc[i, 0] = -cp * st * pd * pd - cp * st * td * td - 2.0 * sp * ct * pd * td
        acc[i, 1] = -sp * st * pd * pd - sp * st * td * td + 2.0 * cp * ct * pd * td
        acc[i, 2] = -ct * td * td
    # W = [u_1 u_2 u_3]; row i of W^{-1} is (u_j x u_k) / det W, (i, j, k) cyclic.
    w_inv = np.empty((3, 3))
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        w_inv[i, 0] = u[j, 1] * u[k, 2] - u[j, 2] * u[k, 1]
        w_inv[i, 1] = u[j, 2] * u[k, 0] - u[j, 0] * u[k, 2]
        w_inv[i, 2] = u[j, 0] * u[k, 1] - u[j, 1] * u[k, 0]
    det = u[0, 0] * w_inv[0, 0] + u[0, 1] * w_inv[0, 1] + u[0, 2] * w_inv[0, 2]
    if abs(det) < SINGULAR_TOL:
        return False
    for i in range(3):
        for b in range(3):
            w_inv[i, b] /= det
    # Load: m_p g + w_e, g = [0, 0, -g]; the static tensions t_i = (W^{-1} (m_p g + w_e))_i.
    load0 = external_force[0]
    load1 = external_force[1]
    load2 = -load_mass * gravity + external_force[2]
    for i in range(3):
        m_i, l_i = quad_mass[i], lengths[i]
        t_i = w_inv[i, 0] * load0 + w_inv[i, 1] * load1 + w_inv[i, 2] * load2
        for a in range(3):
            row = 3 * i + a
            for col in range(9):
                D[row, col] = 0.0
            for b in range(3):
                D[row, b] = load_mass * u[i, a] * w_inv[i, b]
            D[row, a] += m_i
            D[row, 3 + 2 * i] = m_i * l_i * u_phi[i, a]
            D[row, 4 + 2 * i] = m_i * l_i * u_theta[i, a]
            g_a = -gravity if a == 2 else 0.0
            G[row] = m_i * (l_i * acc[i, a] - g_a) - u[i, a] * t_i
    return True


@nb.njit(**_JIT)
def acts_dynamics_terms_rows(
    X: np.ndarray, X_dot: np.ndarray, external_force: np.ndarray, quad_mass: np.ndarray,
    lengths: np.ndarray, load_mass: float, gravity: float, D: np.ndarray, G: np.ndarray,
) -> int:
    """:func:`acts_dynamics_terms` over B rows ((B, 9), (B, 3) in; (B, 9, 9), (B, 9) out).

    Returns the first row with coplanar cables, or -1.
    """
    bad = -1
    for b in range(X.shape[0]):
        if not acts_dynamics_terms(X[b], X_dot[b], external_force[b], quad_mass, lengths,
                                   load_mass, gravity, D[b], G[b]) and bad < 0:
            bad = b
    return bad


@nb.njit(**_JIT)
def acts_inverse_dynamics_rows(
    X: np.ndarray, X_dot: np.ndarray, X_ddot: np.ndarray, external_force: np.ndarray,
    quad_mass: np.ndarray, lengths: np.ndarray, load_mass: float, gravity: float,
    thrust: np.ndarray,
) -> int:
    """Thrust f = D Xddot + G_total (B, 9), N, of B rows of X, X_dot, X_ddot (B, 9), w_e (B, 3).

    Returns the first row with coplanar cables (its thrust left unwritten), or -1.
    """
    bad = -1
    D = np.empty((9, 9))
    G = np.empty(9)
    for b in range(X.shape[0]):
        if not acts_dynamics_terms(X[b], X_dot[b], external_force[b], quad_mass, lengths,
                                   load_mass, gravity, D, G):
            if bad < 0:
                bad = b
            continue
        for row in range(9):
            f = G[row]
            for col in range(9):
                f += D[row, col] * X_ddot[b, col]
            thrust[b, row] = f
    return bad
