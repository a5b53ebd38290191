"""Dynamic model of the Flying Parallel Robot (paper, FPR part; numpy, no MuJoCo).

The robot is a kinematic tree: the platform (free), three legs on hinges at the platform,
and a quadrotor on a spherical joint at each leg's end. As in the paper, each quadrotor is
reduced to a point mass at its leg's end: the spherical joint decouples its rotation, which
its own attitude loop controls, and its thrust f_i (N, world) acts at that point.

Coordinates (the order of MuJoCo's ``qpos``/``qvel`` for the free joint and the hinges):

- q = (p, h, theta): platform position p (m, world), orientation h (unit quaternion w, x,
  y, z, platform to world) and the three leg angles theta (rad), 10 numbers;
- nu = (v, omega, theta_dot): platform linear velocity v (m/s, world), angular velocity
  omega (rad/s, platform frame) and leg rates (rad/s), 9 numbers.

Leg i is hinged at r_i = rho e_r,i (platform frame, e_r,i the radial direction at the
attachment azimuth phi_i) about the tangent axis a_i = e_r,i x e_z; its direction is
u_i = cos(theta_i) e_r,i + sin(theta_i) e_z, so theta_i is the elevation above the platform
plane. Dynamics, the paper's eq. 9:

    M(q) nu_dot + C(q, nu) nu + g(q) = tau + tau_e,    tau = J(q)^T f,

with J the Jacobian of the three quadrotor positions (9 x 9) and f = (f_1, f_2, f_3).
M and C are assembled body by body from the velocity Jacobians of each body's centre of
mass (J_v) and of its angular velocity (J_w, world frame):

    M = sum m J_v^T J_v + J_w^T I_w J_w,
    C = sum m J_v^T J_v_dot + J_w^T (I_w J_w_dot + [w]x I_w J_w),

which is Newton-Euler projected on nu (Kane's equations) and makes M_dot - 2 C
skew-symmetric.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from multilift.configs.fpr_schema import FprConfig
from multilift.envs.models.compiled_coordinates import flycrane_coordinates_rows
from multilift.envs.models.rotations import quaternion_from_rotation, rotation_from_quaternion

FloatArray = NDArray[np.float64]

#: Sizes of q and nu, and of the controller coordinates [p, eta, theta] (ZYX Euler angles).
NQ, NV, NK = 10, 9, 9
_EZ = np.array([0.0, 0.0, 1.0])


def _axis(k: int, angle: float) -> FloatArray:
    """Rotation by ``angle`` (rad) about axis k of the frame."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = (k + 1) % 3, (k + 2) % 3
    out = np.eye(3)
    out[i, i], out[i, j], out[j, i], out[j, j] = c, -s, s, c
    return out


def euler_rate_matrix(eta: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """E(eta) with omega = E eta_dot, and its partial derivatives.

    omega is the body-frame angular velocity of the ZYX angles eta = [phi, theta, psi]
    (rad); the derivatives dE/dphi and dE/dtheta come stacked (2, 3, 3).
    """
    phi, theta = (float(v) for v in np.asarray(eta, dtype=float)[:2])
    sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    e = np.array([[1.0, 0.0, -st], [0.0, cp, sp * ct], [0.0, -sp, cp * ct]])
    d_phi = np.array([[0.0, 0.0, 0.0], [0.0, -sp, cp * ct], [0.0, -cp, -sp * ct]])
    d_theta = np.array([[0.0, 0.0, -ct], [0.0, 0.0, -sp * st], [0.0, 0.0, -cp * st]])
    return e, np.stack([d_phi, d_theta])


def reduced_state(x: ArrayLike, x_dot: ArrayLike, x_ddot: ArrayLike | None = None
                  ) -> tuple[FloatArray, FloatArray, FloatArray | None]:
    """The model's q (10,), nu (9,) and nu_dot (9,) of coordinates x = [p, eta, theta] (9,).

    R = Rz(psi) Ry(theta) Rx(phi); omega = E(eta) eta_dot (body frame) and
    omega_dot = E eta_ddot + E_dot eta_dot.
    """
    x, xd = np.asarray(x, dtype=float), np.asarray(x_dot, dtype=float)
    eta = x[3:6]
    rot = _axis(2, eta[2]) @ _axis(1, eta[1]) @ _axis(0, eta[0])
    q = np.concatenate([x[:3], quaternion_from_rotation(rot), x[6:9]])
    e, de = euler_rate_matrix(eta)
    nu = np.concatenate([xd[:3], e @ xd[3:6], xd[6:9]])
    if x_ddot is None:
        return q, nu, None
    xdd = np.asarray(x_ddot, dtype=float)
    e_dot = de[0] * xd[3] + de[1] * xd[4]
    nu_dot = np.concatenate([xdd[:3], e @ xdd[3:6] + e_dot @ xd[3:6], xdd[6:9]])
    return q, nu, nu_dot


def _skew(a: FloatArray) -> FloatArray:
    """Cross-product matrix [a]x (3, 3): [a]x b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


@dataclass(frozen=True)
class FprModel:
    """Nominal FPR model: kinematics, Jacobian and eq. 9 terms.

    Attributes:
        platform_mass: Platform mass (kg); its centre of mass is the platform's origin.
        platform_inertia: Platform inertia about its centre (kg m^2, platform frame, 3x3).
        radial: Radial unit vectors e_r,i of the attachment points (3, 3), platform frame.
        attach: Hinge points r_i (m, platform frame), (3, 3).
        hinge_axes: Hinge axes a_i = e_r,i x e_z (platform frame), (3, 3).
        leg_length: Hinge to spherical joint (m).
        leg_mass: Leg mass (kg), centre of mass at mid-length.
        leg_inertia: Leg principal moments about its centre (kg m^2): along the leg,
            along the hinge axis, and the third axis.
        quad_mass: Quadrotor mass (kg), a point mass at the leg's end.
        gravity: Gravitational acceleration (m/s^2) along -z of the world.
    """

    platform_mass: float
    platform_inertia: FloatArray
    radial: FloatArray
    attach: FloatArray
    hinge_axes: FloatArray
    leg_length: float
    leg_mass: float
    leg_inertia: FloatArray
    quad_mass: float
    gravity: float

    #: The team as the env core counts it: 3 quadrotors, no cables, a 6-DoF load.
    n, m, d = 3, 0, 6

    @classmethod
    def from_config(cls, cfg: FprConfig) -> FprModel:
        """The nominal model of an :class:`FprConfig`."""
        phi = np.deg2rad(np.asarray(cfg.attachment_azimuths_deg, dtype=float))
        radial = np.stack([np.cos(phi), np.sin(phi), np.zeros(3)], axis=1)
        return cls(
            platform_mass=cfg.platform.mass,
            platform_inertia=np.diag(np.asarray(cfg.platform.inertia, dtype=float)),
            radial=radial,
            attach=cfg.platform.radius * radial,
            hinge_axes=np.cross(radial, _EZ),
            leg_length=cfg.leg.length,
            leg_mass=cfg.leg.mass,
            leg_inertia=np.asarray(cfg.leg.inertia, dtype=float),
            quad_mass=cfg.quadrotor.mass,
            gravity=cfg.physics.gravity,
        )

    # --- kinematics ---------------------------------------------------------------------

    @staticmethod
    def split(q: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(p (m), rotation platform to world (3, 3), leg angles (rad)) of q (10,)."""
        qv = np.asarray(q, dtype=float)
        if qv.shape != (NQ,):
            raise ValueError(f"q must have shape ({NQ},), got {qv.shape}")
        return qv[:3], rotation_from_quaternion(qv[3:7]), qv[7:]

    def leg_directions(self, theta: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Leg directions u_i and their derivatives du_i/dtheta_i (3, 3), platform frame."""
        th = np.asarray(theta, dtype=float)[:, None]
        u = np.cos(th) * self.radial + np.sin(th) * _EZ
        du = -np.sin(th) * self.radial + np.cos(th) * _EZ
        return u, du

    def leg_rotations(self, theta: ArrayLike) -> FloatArray:
        """Leg frames in the platform frame (3, 3, 3): columns u_i, a_i, u_i x a_i."""
        u, _ = self.leg_directions(theta)
        third = np.cross(u, self.hinge_axes)
        return np.stack([u, self.hinge_axes, third], axis=2)

    def quadrotor_positions(self, q: ArrayLike) -> FloatArray:
        """Quadrotor centres x_i = p + R (r_i + l u_i) (m, world), (3, 3)."""
        p, rot, theta = self.split(q)
        u, _ = self.leg_directions(theta)
        return p + (self.attach + self.leg_length * u) @ rot.T

    def _point_jacobians(
        self, rot: FloatArray, theta: FloatArray, omega: FloatArray, theta_dot: FloatArray,
        s: float,
    ) -> list[tuple[FloatArray, FloatArray]]:
        """(J_v, J_v_dot) (3, 9) of the point at distance ``s`` along each leg.

        x = p + R c, c = r_i + s u_i: x_dot = v - R [c]x omega + R s du_i theta_dot_i.
        """
        u, du = self.leg_directions(theta)
        out = []
        for i in range(3):
            c, dc = self.attach[i] + s * u[i], s * du[i]
            c_dot = dc * theta_dot[i]
            jac = np.zeros((3, NV))
            jac[:, :3] = np.eye(3)
            jac[:, 3:6] = -rot @ _skew(c)
            jac[:, 6 + i] = rot @ dc
            jac_dot = np.zeros((3, NV))
            w = _skew(omega)
            jac_dot[:, 3:6] = -rot @ (w @ _skew(c) + _skew(c_dot))
            jac_dot[:, 6 + i] = rot @ (w @ dc - s * u[i] * theta_dot[i])
            out.append((jac, jac_dot))
        return out

    def coordinates(
        self, quad_pos: ArrayLike, quad_vel: ArrayLike, load_pos: ArrayLike,
        load_vel: ArrayLike, load_rot: ArrayLike, load_omega: ArrayLike,
    ) -> tuple[FloatArray, FloatArray]:
        """Controller coordinates x = [p, eta, theta] (..., 9) and their rates of poses.

        theta_i = atan2(d . e_z, d . e_r,i) with d = R^T (x_i - p) - r_i, the elevation of
        the leg to the measured quadrotor (the paper's "leg angles from relative
        position"); eta the ZYX Euler angles of R; the compiled closed form the step
        kernel uses (the Fly-Crane's, with the hinge points as anchors and e_r,i as
        normals). Batch dims allowed.

        Args:
            quad_pos: Quadrotor positions (..., 3, 3), m, world.
            quad_vel: Quadrotor velocities (..., 3, 3), m/s.
            load_pos: Platform position (..., 3), m.
            load_vel: Platform velocity (..., 3), m/s.
            load_rot: Platform rotation (..., 3, 3), platform to world.
            load_omega: Platform angular velocity (..., 3), rad/s, platform frame.
        """
        parts = [(quad_pos, (3, 3)), (quad_vel, (3, 3)), (load_pos, (3,)), (load_vel, (3,)),
                 (load_rot, (3, 3)), (load_omega, (3,))]
        arrays = [np.asarray(a, dtype=float) for a, _ in parts]
        batch = arrays[2].shape[:-1]
        rows = [np.ascontiguousarray(np.broadcast_to(a, batch + t)).reshape((-1,) + t)
                for a, (_, t) in zip(arrays, parts, strict=True)]
        x = np.empty(batch + (NK,))
        x_dot = np.empty(batch + (NK,))
        # mypy cannot count the arguments *rows stands for (numba checks them).
        flycrane_coordinates_rows(*rows, np.ascontiguousarray(self.attach),  # type: ignore[call-arg]
                                  np.ascontiguousarray(self.radial), x.reshape(-1, NK),
                                  x_dot.reshape(-1, NK))
        return x, x_dot

    def static_thrusts(self, q: ArrayLike, external: ArrayLike | None = None) -> FloatArray:
        """Thrusts f (3, 3), N, that hold q at rest: J^T f = g(q) - tau_e (eq. 9, nu = 0)."""
        tau = self.gravity_vector(q)
        if external is not None:
            tau = tau - np.asarray(external, dtype=float)
        return np.linalg.solve(self.jacobian(q).T, tau).reshape(3, 3)

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """J (9, 9): the quadrotor centres' velocities (m/s, world, stacked) are J nu."""
        _, rot, theta = self.split(q)
        pts = self._point_jacobians(rot, theta, np.zeros(3), np.zeros(3), self.leg_length)
        return np.concatenate([jac for jac, _ in pts], axis=0)

    def actuation(self, q: ArrayLike, thrusts: ArrayLike) -> FloatArray:
        """Generalized force tau = J^T f (9,) of thrusts f (3, 3) (N, world), eq. 9."""
        f = np.asarray(thrusts, dtype=float).reshape(9)
        return self.jacobian(q).T @ f

    # --- dynamics, eq. 9 ----------------------------------------------------------------

    def _bodies(
        self, q: ArrayLike, nu: ArrayLike
    ) -> list[tuple[float, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]]:
        """(m, J_v, J_v_dot, I_w, J_w, J_w_dot) of every body (world frame).

        A point mass (a quadrotor) has I_w = 0 and J_w = J_w_dot = 0.
        """
        _, rot, theta = self.split(q)
        nuv = np.asarray(nu, dtype=float)
        if nuv.shape != (NV,):
            raise ValueError(f"nu must have shape ({NV},), got {nuv.shape}")
        omega, theta_dot = nuv[3:6], nuv[6:]
        w = _skew(omega)
        bodies = []
        # Platform: centre at the origin, world angular velocity R omega.
        jv = np.zeros((3, NV))
        jv[:, :3] = np.eye(3)
        jw = np.zeros((3, NV))
        jw[:, 3:6] = rot
        jw_dot = np.zeros((3, NV))
        jw_dot[:, 3:6] = rot @ w
        bodies.append((self.platform_mass, jv, np.zeros((3, NV)),
                       rot @ self.platform_inertia @ rot.T, jw, jw_dot))
        # Legs: rigid rods, world angular velocity R (omega + a_i theta_dot_i).
        legs = self._point_jacobians(rot, theta, omega, theta_dot, 0.5 * self.leg_length)
        frames = self.leg_rotations(theta)
        for i, (jv, jv_dot) in enumerate(legs):
            r_leg = rot @ frames[i]
            inertia = r_leg @ np.diag(self.leg_inertia) @ r_leg.T
            jw = np.zeros((3, NV))
            jw[:, 3:6] = rot
            jw[:, 6 + i] = rot @ self.hinge_axes[i]
            jw_dot = np.zeros((3, NV))
            jw_dot[:, 3:6] = rot @ w
            jw_dot[:, 6 + i] = rot @ w @ self.hinge_axes[i]
            bodies.append((self.leg_mass, jv, jv_dot, inertia, jw, jw_dot))
        # Quadrotors: point masses at the legs' ends.
        for jv, jv_dot in self._point_jacobians(rot, theta, omega, theta_dot, self.leg_length):
            zero = np.zeros((3, NV))
            bodies.append((self.quad_mass, jv, jv_dot, np.zeros((3, 3)), zero, zero))
        return bodies

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """M(q) (9, 9), symmetric positive definite (kg, kg m, kg m^2 blocks)."""
        out = np.zeros((NV, NV))
        for m, jv, _, inertia, jw, _ in self._bodies(q, np.zeros(NV)):
            out += m * jv.T @ jv + jw.T @ inertia @ jw
        return out

    def coriolis(self, q: ArrayLike, nu: ArrayLike) -> FloatArray:
        """C(q, nu) (9, 9) with M_dot - 2 C skew-symmetric; C nu is the velocity bias."""
        nuv = np.asarray(nu, dtype=float)
        out = np.zeros((NV, NV))
        for m, jv, jv_dot, inertia, jw, jw_dot in self._bodies(q, nuv):
            # Kane / projected Newton-Euler: m v_dot = F, I w_dot + w x I w = T (eq. 9's C).
            out += m * jv.T @ jv_dot + jw.T @ (inertia @ jw_dot + _skew(jw @ nuv) @ inertia @ jw)
        return out

    def gravity_vector(self, q: ArrayLike) -> FloatArray:
        """g(q) (9,): generalized gravity on the left of eq. 9 (N, N m)."""
        out = np.zeros(NV)
        for m, jv, *_ in self._bodies(q, np.zeros(NV)):
            out += m * self.gravity * jv.T @ _EZ
        return out

    def dynamics_terms(self, q: ArrayLike, nu: ArrayLike
                       ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """M(q), C(q, nu), g(q) of eq. 9 and J(q) in one pass over the bodies (see each)."""
        nuv = np.asarray(nu, dtype=float)
        mass, cor, grav = np.zeros((NV, NV)), np.zeros((NV, NV)), np.zeros(NV)
        bodies = self._bodies(q, nuv)
        for m, jv, jv_dot, inertia, jw, jw_dot in bodies:
            mass += m * jv.T @ jv + jw.T @ inertia @ jw
            cor += m * jv.T @ jv_dot + jw.T @ (inertia @ jw_dot + _skew(jw @ nuv) @ inertia @ jw)
            grav += m * self.gravity * jv.T @ _EZ
        # The quadrotors (the last three bodies) are the points J maps nu to.
        return mass, cor, grav, np.concatenate([body[1] for body in bodies[-3:]], axis=0)

    def bias(self, q: ArrayLike, nu: ArrayLike) -> FloatArray:
        """C(q, nu) nu + g(q) (9,), MuJoCo's ``qfrc_bias`` of the reduced robot."""
        nuv = np.asarray(nu, dtype=float)
        return self.coriolis(q, nuv) @ nuv + self.gravity_vector(q)

    def acceleration(self, q: ArrayLike, nu: ArrayLike, tau: ArrayLike) -> FloatArray:
        """nu_dot (9,) from eq. 9 with the generalized force tau + tau_e = ``tau``."""
        rhs = np.asarray(tau, dtype=float) - self.bias(q, nu)
        return np.asarray(np.linalg.solve(self.mass_matrix(q), rhs), dtype=float)
