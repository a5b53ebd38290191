"""Taut-cable dynamics of n point-mass quadrotors and a load, compiled, one substep a call.

The ACTS paper's dynamic model ("Dynamics of Platform and Quadrotor", the DGM its IDM
inverts), with the tensions solved from the cable constraints at every step instead of
read from a simulator:

- quadrotor i:  m_i xdd_i = f_i + f_ext,i + m_i g - sum_{j on i} t_j u_j
- load:         m_p xdd_p = sum_j t_j u_j + m_p g + f_ext,p      (W t + m_p g + w_e)
- rigid load:   I wd = sum_j b_j x (R^T t_j u_j) + R^T tau_ext - w x I w  (body frame,
  principal I)
- cable j:      phi_j = (|r_j|^2 - L_j^2) / 2 = 0,  r_j = x_i - x_p - R b_j,  u_j = r_j / |r_j|

With generalised velocities nu = [v_1 .. v_n, v_p, w], mass matrix M and constraint
Jacobian G (phi_dot = G nu; row j holds r_j at quadrotor i, -r_j at the load and
-s_j = -(b_j x R^T r_j) at w), the multipliers lambda solve

    G M^-1 G^T lambda = -c - G M^-1 f - 2 w_c phi_dot - w_c^2 phi

(c_j = |r_dot_j|^2 - r_j . (w_w x (w_w x R b_j)), the velocity-product terms of phi_dd_j;
f the applied forces): Baumgarte's drift stabilisation, critically damped at the rate
w_c = 1 / physics.cable_timeconst, the time constant of the MuJoCo cable limit (its
solref), so both backends pull a stretched cable back alike. The tension is
t_j = -lambda_j |r_j|; the constraint force on the bodies is G^T lambda.

A cable pulls or is slack, never pushes: the multipliers solve the linear
complementarity problem over the cables in play (within :data:`TAUT_WITHIN` of their
length, or pulling at the last solve; the others are slack), t_j >= 0, phi_dd_j <= its
Baumgarte target, one of the two equalities for each cable, by principal pivoting
(Murty's least-index rule, finite for the SPD G M^-1 G^T) from the all-taut solve. A
slack cable lets its quadrotor fly free; one that comes taut again is caught by the same
critically damped correction as MuJoCo's soft limit (solref time constant, damping
ratio 1).

Integrator: semi-implicit (symplectic) Euler at the physics rate, v += h a, then x += h v
and q = q (x) exp(h w / 2) with the new velocities. It is what MuJoCo's integrators reduce
to here (no joint damping), so the sim-to-sim comparison measures the cable models rather
than two integrators; it is symplectic (energy error bounded, no secular drift: tested),
and the onboard loops, which run once per physics step, hold their command over the
step, so RK4 would buy accuracy the inputs do not have at 4 times the cost.

State vector of one copy (SI units, world frame unless said), see :func:`x_offsets`::

    time | quad_pos 3n | quad_vel 3n | load_pos 3 | load_vel 3 | load_quat 4 (w x y z) |
    load_omega 3 (body) | thrust 3n (applied) | tension m | quad_force 3n | load_force 3 |
    load_torque 3 (external, world frame) | attitude 11n (with the attitude lag, per
    quadrotor: quaternion 4 (w x y z), body rates 3, rotor thrusts 4)

With the attitude lag a quadrotor is a point mass with the rotation of a rigid body:
the onboard loops' ``rigid_body`` branch (geometric attitude control, the mixer's
allocation to four rotors, the rotor limits) writes its rotor thrusts, and
[f, tau] = A @ rotor_thrusts (:func:`multilift.envs.flight.rotors.mixer_matrix`, the
MuJoCo motors' gear) gives the thrust f R e_3 on the point mass and the body torque of
J w_dot = tau - w x J w (principal J), integrated as the load's rotation is. So rotor
saturation shapes the flight as it does in MuJoCo's ``rigid_body`` scene; the cables pull
at the centre of mass and put no torque on a quadrotor, there as here.

Constants (:func:`p_offsets`, one vector shared by the copies)::

    rigid | gravity | w_c | load_mass | load_inertia 3 | quad_mass n | length m |
    anchor 3m (load frame) | cable_quad m | quad_radius | load_radius | load_thickness |
    attitude_lag (0 or 1) | quad_inertia 3 | mixer 16 (A, row-major)
"""

from __future__ import annotations

import numba as nb
import numpy as np

from multilift.envs.models import JIT as _JIT
from multilift.envs.models.rotations import quat_to_rot

#: Scratch rows per cable of :func:`substep`: r, r_dot, R b, s = b x R^T r.
N_SCRATCH = 4
#: Entries per quadrotor of the attitude block: quaternion, body rates, rotor thrusts.
N_ATTITUDE = 11
#: A slack cable this close to its length or longer (m) is taut again: its tension is
#: solved for (MuJoCo's limit: from the length on). One that pulled at the last solve stays
#: in the solve whatever the integrator's drift of its length, until it would push.
TAUT_WITHIN = 1e-6
#: Pivots of the complementarity solve, per cable (Murty's rule needs a few per cable).
_PIVOTS_PER_CABLE = 4


@nb.njit(inline="always", **_JIT)
def x_offsets(n: int, m: int) -> tuple[int, int, int, int, int, int, int, int, int, int,
                                        int, int, int, int]:
    """Start of each block of the state vector, then its size.

    Order: time, quad_pos, quad_vel, load_pos, load_vel, load_quat, load_omega, thrust,
    tension, quad_force, load_force, load_torque, attitude, size.
    """
    qp = 1
    qv = qp + 3 * n
    lp = qv + 3 * n
    thrust = lp + 13
    tension = thrust + 3 * n
    qf = tension + m
    lf = qf + 3 * n
    return (0, qp, qv, lp, lp + 3, lp + 6, lp + 10, thrust, tension, qf, lf, lf + 3, lf + 6,
            lf + 6 + N_ATTITUDE * n)


@nb.njit(inline="always", **_JIT)
def p_offsets(n: int, m: int) -> tuple[int, int, int, int, int, int, int, int, int, int,
                                        int, int, int, int, int, int]:
    """Start of each block of the constants vector, then its size.

    Order: rigid, gravity, w_c, load_mass, load_inertia, quad_mass, length, anchor,
    cable_quad, quad_radius, load_radius, load_thickness, attitude_lag, quad_inertia,
    mixer, size.
    """
    inertia = 4
    quad_mass = inertia + 3
    length = quad_mass + n
    anchor = length + m
    cable_quad = anchor + 3 * m
    radius = cable_quad + m
    return (0, 1, 2, 3, inertia, quad_mass, length, anchor, cable_quad, radius, radius + 1,
            radius + 2, radius + 3, radius + 4, radius + 7, radius + 23)


@nb.njit(inline="always", **_JIT)
def _solve_spd(a: np.ndarray, b: np.ndarray, k: int) -> bool:
    """Solve a x = b in place (b becomes x) by Cholesky; a (k, k) SPD is overwritten."""
    for j in range(k):
        d = a[j, j]
        for c in range(j):
            d -= a[j, c] * a[j, c]
        if not d > 0.0:
            return False
        d = np.sqrt(d)
        a[j, j] = d
        for i in range(j + 1, k):
            s = a[i, j]
            for c in range(j):
                s -= a[i, c] * a[j, c]
            a[i, j] = s / d
    for i in range(k):  # L y = b
        s = b[i]
        for c in range(i):
            s -= a[i, c] * b[c]
        b[i] = s / a[i, i]
    for i in range(k - 1, -1, -1):  # L^T x = y
        s = b[i]
        for c in range(i + 1, k):
            s -= a[c, i] * b[c]
        b[i] = s / a[i, i]
    return True


@nb.njit(inline="always", **_JIT)
def _free_accelerations(x: np.ndarray, p: np.ndarray, n: int, m: int, acc: np.ndarray,
                        rot: np.ndarray) -> None:
    """Accelerations without the cables: applied forces, torque, gravity, -w x I w; rotation."""
    (_, _, _, _, _, o_lq, o_lw, o_thr, _, o_qf, o_lf, o_lt, _, _) = x_offsets(n, m)
    (_, p_g, _, p_ml, p_il, p_mq, _, _, _, _, _, _, _, _, _, _) = p_offsets(n, m)
    g, ml = p[p_g], p[p_ml]
    for i in range(n):
        mi = p[p_mq + i]
        for a in range(3):
            acc[i, a] = (x[o_thr + 3 * i + a] + x[o_qf + 3 * i + a]) / mi
        acc[i, 2] -= g
    for a in range(3):
        acc[n, a] = x[o_lf + a] / ml
        acc[n + 1, a] = 0.0
    acc[n, 2] -= g
    for a in range(3):
        for b in range(3):
            rot[a, b] = 1.0 if a == b else 0.0
    if p[0] != 0.0:
        quat_to_rot(x[o_lq], x[o_lq + 1], x[o_lq + 2], x[o_lq + 3], rot)
        ix, iy, iz = p[p_il], p[p_il + 1], p[p_il + 2]
        w0, w1, w2 = x[o_lw], x[o_lw + 1], x[o_lw + 2]
        t0, t1, t2 = x[o_lt], x[o_lt + 1], x[o_lt + 2]  # R^T tau_ext: body-frame torque
        acc[n + 1, 0] = (rot[0, 0] * t0 + rot[1, 0] * t1 + rot[2, 0] * t2
                         - (w1 * iz * w2 - w2 * iy * w1)) / ix
        acc[n + 1, 1] = (rot[0, 1] * t0 + rot[1, 1] * t1 + rot[2, 1] * t2
                         - (w2 * ix * w0 - w0 * iz * w2)) / iy
        acc[n + 1, 2] = (rot[0, 2] * t0 + rot[1, 2] * t1 + rot[2, 2] * t2
                         - (w0 * iy * w1 - w1 * ix * w0)) / iz


@nb.njit(inline="always", **_JIT)
def _cable_row(x: np.ndarray, p: np.ndarray, n: int, m: int, j: int, acc: np.ndarray,
               scratch: np.ndarray, rot: np.ndarray) -> float:
    """Cable j's r, r_dot, R b and s rows (into scratch) and its right-hand side.

    The right-hand side is -c_j - G_j a_0 - 2 w_c phi_dot_j - w_c^2 phi_j, with a_0 the
    free accelerations in ``acc``.
    """
    (_, o_qp, o_qv, o_lp, o_lv, _, o_lw, _, _, _, _, _, _, _) = x_offsets(n, m)
    (_, _, p_wc, _, _, _, p_len, p_anc, p_cq, _, _, _, _, _, _, _) = p_offsets(n, m)
    r, rd, bw, s = scratch[0], scratch[1], scratch[2], scratch[3]
    i = int(p[p_cq + j])
    w0, w1, w2 = x[o_lw], x[o_lw + 1], x[o_lw + 2]
    ww = (rot[0, 0] * w0 + rot[0, 1] * w1 + rot[0, 2] * w2,  # world angular velocity R w
          rot[1, 0] * w0 + rot[1, 1] * w1 + rot[1, 2] * w2,
          rot[2, 0] * w0 + rot[2, 1] * w1 + rot[2, 2] * w2)
    b0, b1, b2 = p[p_anc + 3 * j], p[p_anc + 3 * j + 1], p[p_anc + 3 * j + 2]
    for a in range(3):
        bw[j, a] = rot[a, 0] * b0 + rot[a, 1] * b1 + rot[a, 2] * b2
    wb = ww[0] * bw[j, 0] + ww[1] * bw[j, 1] + ww[2] * bw[j, 2]
    wsq = ww[0] * ww[0] + ww[1] * ww[1] + ww[2] * ww[2]
    r2, rd2, rr, ra, cen = 0.0, 0.0, 0.0, 0.0, 0.0
    for a in range(3):
        a1, a2 = (a + 1) % 3, (a + 2) % 3
        vb = ww[a1] * bw[j, a2] - ww[a2] * bw[j, a1]  # d/dt (R b) = w_w x R b
        r[j, a] = x[o_qp + 3 * i + a] - x[o_lp + a] - bw[j, a]
        rd[j, a] = x[o_qv + 3 * i + a] - x[o_lv + a] - vb
        r2 += r[j, a] * r[j, a]
        rd2 += rd[j, a] * rd[j, a]
        rr += r[j, a] * rd[j, a]
        ra += r[j, a] * (acc[i, a] - acc[n, a])
        cen += r[j, a] * (ww[a] * wb - wsq * bw[j, a])  # r . w_w x (w_w x R b)
    # s_j = b_j x (R^T r_j), body frame.
    rt0 = rot[0, 0] * r[j, 0] + rot[1, 0] * r[j, 1] + rot[2, 0] * r[j, 2]
    rt1 = rot[0, 1] * r[j, 0] + rot[1, 1] * r[j, 1] + rot[2, 1] * r[j, 2]
    rt2 = rot[0, 2] * r[j, 0] + rot[1, 2] * r[j, 1] + rot[2, 2] * r[j, 2]
    s[j, 0], s[j, 1], s[j, 2] = b1 * rt2 - b2 * rt1, b2 * rt0 - b0 * rt2, b0 * rt1 - b1 * rt0
    ra -= s[j, 0] * acc[n + 1, 0] + s[j, 1] * acc[n + 1, 1] + s[j, 2] * acc[n + 1, 2]
    wc, length = p[p_wc], p[p_len + j]
    phi = 0.5 * (r2 - length * length)
    return -(rd2 - cen) - ra - 2.0 * wc * rr - wc * wc * phi


@nb.njit(inline="always", **_JIT)
def _in_play(last_tension: float, r: np.ndarray, length: float, j: int) -> bool:
    """Whether cable j's tension is solved for: it pulled at the last solve, or it is taut.

    Taut: within :data:`TAUT_WITHIN` of its length L or longer, phi_j > -L TAUT_WITHIN.
    """
    return last_tension > 0.0 or (r[j, 0] ** 2 + r[j, 1] ** 2 + r[j, 2] ** 2
                                  - length * length > -2.0 * length * TAUT_WITHIN)


@nb.njit(inline="always", **_JIT)
def _constraint_matrix(p: np.ndarray, n: int, m: int, scratch: np.ndarray,
                       a_mat: np.ndarray) -> None:
    """A = G M^-1 G^T (m, m) into a_mat, from the r and s rows in scratch."""
    (_, _, _, p_ml, p_il, p_mq, _, _, p_cq, _, _, _, _, _, _, _) = p_offsets(n, m)
    rigid = p[0] != 0.0
    ml, ix, iy, iz = p[p_ml], p[p_il], p[p_il + 1], p[p_il + 2]
    r, s = scratch[0], scratch[3]
    for j in range(m):
        i = int(p[p_cq + j])
        for k in range(j + 1):
            rr = r[j, 0] * r[k, 0] + r[j, 1] * r[k, 1] + r[j, 2] * r[k, 2]
            v = rr / ml + (rr / p[p_mq + i] if int(p[p_cq + k]) == i else 0.0)
            if rigid:
                v += s[j, 0] * s[k, 0] / ix + s[j, 1] * s[k, 1] / iy + s[j, 2] * s[k, 2] / iz
            a_mat[j, k] = v
            a_mat[k, j] = v


@nb.njit(**_JIT)
def _complementarity(a_mat: np.ndarray, rhs: np.ndarray, taut: np.ndarray, lam: np.ndarray,
                     m: int) -> bool:
    """Multipliers lam (m,) of the cables that pull (lam <= 0) or are slack (lam = 0).

    The LCP over the taut cables: A lam - rhs = 0 where lam < 0, A lam - rhs <= 0 where
    lam = 0 (phi_dd at most its target: the cable does not stretch). Principal pivoting
    from the all-taut set, flipping the first cable that violates its condition (Murty's
    least-index rule). ``a_mat`` (A) and ``rhs`` are kept. False if a solve is singular.
    """
    active = taut.copy()
    factor, b = np.empty((m, m)), np.empty(m)
    idx = np.empty(m, dtype=np.int64)
    for _ in range(_PIVOTS_PER_CABLE * m + 1):
        k = 0
        for j in range(m):
            if active[j]:
                idx[k] = j
                k += 1
        for a in range(k):
            b[a] = rhs[idx[a]]
            for c in range(k):
                factor[a, c] = a_mat[idx[a], idx[c]]
        if not _solve_spd(factor, b, k):
            return False
        lam[:] = 0.0
        for a in range(k):
            lam[idx[a]] = b[a]
        flip = -1
        for j in range(m):
            if active[j]:
                if lam[j] > 0.0:  # it would push: let it go slack
                    flip = j
                    break
            elif taut[j]:
                stretch = -rhs[j]
                for c in range(m):
                    stretch += a_mat[j, c] * lam[c]
                if stretch > 0.0:  # slack, it would stretch: it pulls
                    flip = j
                    break
        if flip < 0:
            return True
        active[flip] = not active[flip]
    return True


@nb.njit(**_JIT)
def accelerations(x: np.ndarray, p: np.ndarray, n: int, m: int, acc: np.ndarray,
                  scratch: np.ndarray, a_mat: np.ndarray, lam: np.ndarray,
                  rot: np.ndarray) -> bool:
    """Accelerations of every body and the cable tensions (written to x) at state x.

    Args:
        x: State vector of one copy (see the module docstring); its tension block is
            written, N.
        p: Constants vector.
        n: Number of quadrotors.
        m: Number of cables.
        acc: Output (n + 2, 3): quadrotor accelerations, load acceleration (m/s^2) and
            load angular acceleration (body frame, rad/s^2; 0 for a point mass).
        scratch: Scratch (N_SCRATCH, m, 3).
        a_mat: Scratch (m, m).
        lam: Scratch (m,): the multipliers.
        rot: Scratch (3, 3): the load rotation.

    Returns:
        False where G M^-1 G^T is singular (cables concurrent or coplanar), else True.
    """
    o_ten = x_offsets(n, m)[8]
    (_, _, _, p_ml, p_il, p_mq, p_len, _, p_cq, _, _, _, _, _, _, _) = p_offsets(n, m)
    rigid = p[0] != 0.0
    ml, ix, iy, iz = p[p_ml], p[p_il], p[p_il + 1], p[p_il + 2]
    r, s = scratch[0], scratch[3]
    _free_accelerations(x, p, n, m, acc, rot)
    for j in range(m):
        lam[j] = _cable_row(x, p, n, m, j, acc, scratch, rot)
    all_taut = True
    for j in range(m):
        all_taut = all_taut and _in_play(x[o_ten + j], r, p[p_len + j], j)
    _constraint_matrix(p, n, m, scratch, a_mat)
    pulls = all_taut
    if all_taut:  # the common case: every cable taut and pulling
        if not _solve_spd(a_mat, lam, m):
            return False
        for j in range(m):
            pulls = pulls and lam[j] <= 0.0
    if not pulls:  # some cable slack or pushing: the complementarity solve
        rhs, taut = np.empty(m), np.empty(m, dtype=np.bool_)
        for j in range(m):
            rhs[j] = _cable_row(x, p, n, m, j, acc, scratch, rot)
            taut[j] = _in_play(x[o_ten + j], r, p[p_len + j], j)
        _constraint_matrix(p, n, m, scratch, a_mat)
        if not _complementarity(a_mat, rhs, taut, lam, m):
            return False
    for j in range(m):  # t_j = -lambda_j |r_j|; the constraint forces G^T lambda
        i = int(p[p_cq + j])
        # 0 - lambda |r|, not -lambda |r|: a slack cable reads 0.0 N, not -0.0.
        x[o_ten + j] = 0.0 - lam[j] * np.sqrt(r[j, 0] ** 2 + r[j, 1] ** 2 + r[j, 2] ** 2)
        for a in range(3):
            acc[i, a] += r[j, a] * lam[j] / p[p_mq + i]
            acc[n, a] -= r[j, a] * lam[j] / ml
        if rigid:
            acc[n + 1, 0] -= s[j, 0] * lam[j] / ix
            acc[n + 1, 1] -= s[j, 1] * lam[j] / iy
            acc[n + 1, 2] -= s[j, 2] * lam[j] / iz
    return True


@nb.njit(inline="always", **_JIT)
def integrate(x: np.ndarray, p: np.ndarray, n: int, m: int, acc: np.ndarray,
              h: float) -> None:
    """One semi-implicit Euler step of length h (s): velocities first, then positions."""
    (_, o_qp, o_qv, o_lp, o_lv, o_lq, o_lw, _, _, _, _, _, _, _) = x_offsets(n, m)
    for i in range(n):
        for a in range(3):
            x[o_qv + 3 * i + a] += h * acc[i, a]
            x[o_qp + 3 * i + a] += h * x[o_qv + 3 * i + a]
    for a in range(3):
        x[o_lv + a] += h * acc[n, a]
        x[o_lp + a] += h * x[o_lv + a]
    if p[0] != 0.0:
        for a in range(3):
            x[o_lw + a] += h * acc[n + 1, a]
        _rotate(x, o_lq, x[o_lw], x[o_lw + 1], x[o_lw + 2], h)
    x[0] += h


@nb.njit(inline="always", **_JIT)
def _rotate(x: np.ndarray, o: int, w0: float, w1: float, w2: float, h: float) -> None:
    """Turn the unit quaternion at x[o]: q <- q (x) exp(h w / 2), w body-frame (rad/s).

    As MuJoCo integrates a free joint's orientation; q stays a unit quaternion.
    """
    speed = np.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    if speed > 0.0:
        half = 0.5 * h * speed
        sn = np.sin(half) / speed
        dw, dx, dy, dz = np.cos(half), sn * w0, sn * w1, sn * w2
        qw, qx, qy, qz = x[o], x[o + 1], x[o + 2], x[o + 3]
        nw = qw * dw - qx * dx - qy * dy - qz * dz
        nx = qw * dx + qx * dw + qy * dz - qz * dy
        ny = qw * dy - qx * dz + qy * dw + qz * dx
        nz = qw * dz + qx * dy - qy * dx + qz * dw
        inv = 1.0 / np.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
        x[o], x[o + 1], x[o + 2], x[o + 3] = nw * inv, nx * inv, ny * inv, nz * inv


@nb.njit(inline="always", **_JIT)
def rotor_thrust_vectors(x: np.ndarray, p: np.ndarray, n: int, m: int,
                         rot: np.ndarray) -> None:
    """Each quadrotor's applied thrust f R e_3 (into x's thrust block) from its rotors.

    f = A[0] @ rotor_thrusts, N (the attitude lag's quadrotors; ``rot`` is (3, 3) scratch).
    """
    o_thr, o_att = x_offsets(n, m)[7], x_offsets(n, m)[12]
    p_mix = p_offsets(n, m)[14]
    for i in range(n):
        o = o_att + N_ATTITUDE * i
        quat_to_rot(x[o], x[o + 1], x[o + 2], x[o + 3], rot)
        f = 0.0
        for k in range(4):
            f += p[p_mix + k] * x[o + 7 + k]
        for a in range(3):
            x[o_thr + 3 * i + a] = f * rot[a, 2]


@nb.njit(inline="always", **_JIT)
def integrate_attitudes(x: np.ndarray, p: np.ndarray, n: int, m: int, h: float) -> None:
    """One semi-implicit Euler step (h, s) of every quadrotor's rotation under its rotors.

    Body torque tau = A[1:4] @ rotor_thrusts (N m), J w_dot = tau - w x J w, then
    w += h w_dot and q <- q (x) exp(h w / 2) with the new rates (as the load's).
    """
    o_att = x_offsets(n, m)[12]
    (_, _, _, _, _, _, _, _, _, _, _, _, _, p_jq, p_mix, _) = p_offsets(n, m)
    j0, j1, j2 = p[p_jq], p[p_jq + 1], p[p_jq + 2]
    for i in range(n):
        o = o_att + N_ATTITUDE * i
        t0, t1, t2 = 0.0, 0.0, 0.0
        for k in range(4):
            f = x[o + 7 + k]
            t0 += p[p_mix + 4 + k] * f
            t1 += p[p_mix + 8 + k] * f
            t2 += p[p_mix + 12 + k] * f
        w0, w1, w2 = x[o + 4], x[o + 5], x[o + 6]
        x[o + 4] = w0 + h * (t0 - (w1 * j2 * w2 - w2 * j1 * w1)) / j0
        x[o + 5] = w1 + h * (t1 - (w2 * j0 * w0 - w0 * j2 * w2)) / j1
        x[o + 6] = w2 + h * (t2 - (w0 * j1 * w1 - w1 * j0 * w0)) / j2
        _rotate(x, o, x[o + 4], x[o + 5], x[o + 6], h)


def energy(x: np.ndarray, p: np.ndarray, n: int, m: int) -> float:
    """Total mechanical energy (J) of a state: kinetic plus gravitational potential."""
    o_qp, o_qv, o_lp, o_lv, _, o_lw = x_offsets(n, m)[1:7]
    po = p_offsets(n, m)
    g, mq = p[po[1]], p[po[5]: po[5] + n]
    qv = x[o_qv: o_qv + 3 * n].reshape(n, 3)
    qp = x[o_qp: o_qp + 3 * n].reshape(n, 3)
    kinetic = 0.5 * float(mq @ np.sum(qv * qv, axis=1))
    kinetic += 0.5 * p[po[3]] * float(x[o_lv: o_lv + 3] @ x[o_lv: o_lv + 3])
    w = x[o_lw: o_lw + 3]
    kinetic += 0.5 * float(np.sum(p[po[4]: po[4] + 3] * w * w))
    potential = g * (float(mq @ qp[:, 2]) + p[po[3]] * x[o_lp + 2])
    return kinetic + potential
