"""ACTS: three quadrotors towing a point-mass load on three cables (Erskine et al. 2018).

Numpy (the coordinates X through the compiled closed form of
:mod:`~multilift.envs.models.compiled_coordinates`). Equations from the ACTS paper
(``acts-wrench-analysis-and-backstepping``), sections "Geometric
Modelling", "Kinematic Modelling", "Dynamic Modelling" and the appendix "Matrices".
Conventions:

- Cable i hangs from quadrotor i; its unit vector points from the load to quadrotor i,
  ``u_i = [cos(phi_i) sin(theta_i), sin(phi_i) sin(theta_i), cos(theta_i)]``
  (``phi_i`` azimuth, ``theta_i`` angle from the vertical, rad).
- Controlled coordinates ``X = [x_p (3, m), C (6, rad)]`` with
  ``C = [phi_1, theta_1, phi_2, theta_2, phi_3, theta_3]``.
- Quadrotor coordinates ``x_Q = [x_1; x_2; x_3]`` (9, m); gravity ``g = [0, 0, -g]``.
- Kinematics ``Xdot = J xdot_Q`` and ``Xddot = J xddot_Q + b``; the paper's appendix
  matrix is ``J^{-1}`` (:meth:`ACTSModel.jacobian_inverse`).
- Inverse dynamics ``f = D Xddot + G_total`` with ``f = [f_1 v_1; f_2 v_2; f_3 v_3]``
  (9, N), see :meth:`ACTSModel.dynamics_terms` for the sign convention.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from multilift.configs.schema import SystemConfig
from multilift.envs.models.acts_geometry import (  # the geometry, re-exported here
    SINGULAR_TOL,
    CableFrames,
    _array,
    _check_cables_not_coplanar,
    _check_cables_not_vertical,
    _copy_prefix,
    _trailing,
    cable_angles,
    cable_frames,
    state_error,
    unit_vectors,
    wrench_matrix,
    wrench_matrix_inverse,
)
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.compiled_coordinates import (
    acts_coordinates_rows,
    acts_dynamics_terms_rows,
    acts_inverse_dynamics_rows,
)

FloatArray = NDArray[np.float64]
_STACKED_EYE = np.tile(np.eye(3), (3, 1))  # d x_i / d x_p for each quadrotor

__all__ = [
    "SINGULAR_TOL", "ACTSModel", "cable_angles", "state_error", "unit_vectors",
    "wrench_matrix",
]


@dataclass(frozen=True, eq=False)
class ACTSModel:
    """Nominal kinematic and dynamic model of a 3-quadrotor, 3-cable ACTS.

    Cable i hangs from quadrotor i. Build it with :meth:`from_config` or
    :meth:`from_cable_model`; a controller's nominal model may differ from the simulator.

    Attributes:
        quad_mass: Quadrotor masses m_i (3,), kg.
        lengths: Cable lengths l_i (3,), m.
        load_mass: Load mass m_p, kg.
        gravity: Gravity magnitude g, m/s^2 (acting along -z).
    """

    quad_mass: FloatArray
    lengths: FloatArray
    load_mass: float
    gravity: float

    def __post_init__(self) -> None:
        for name in ("quad_mass", "lengths"):
            arr = _array(getattr(self, name), (3,), name).copy()
            if np.any(arr <= 0):
                raise ValueError(f"{name} must be positive, got {arr.tolist()}")
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)
        for name in ("load_mass", "gravity"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")

    @classmethod
    def from_cable_model(cls, model: CableSystemModel) -> ACTSModel:
        """Build from the general cable model; it must be 3 quadrotors, 3 cables, a point mass.

        Raises:
            ValueError: if the cable system is not an ACTS.
        """
        if (model.n, model.m, model.d) != (3, 3, 3):
            raise ValueError(
                "ACTSModel needs 3 quadrotors, 3 cables and a point-mass load, got "
                f"n={model.n}, m={model.m}, load dof d={model.d}"
            )
        # n = m = 3 with 1-2 cables per quadrotor makes cable_quad a permutation.
        return cls(
            quad_mass=model.quad_mass,
            lengths=model.lengths[np.argsort(model.cable_quad)],
            load_mass=model.load_mass,
            gravity=model.gravity,
        )

    @classmethod
    def from_config(cls, cfg: SystemConfig) -> ACTSModel:
        """Build from the system config that also builds the simulator."""
        return cls.from_cable_model(CableSystemModel.from_config(cfg))

    @property
    def g_vec(self) -> FloatArray:
        """Gravity vector g = [0, 0, -g] (3,), m/s^2."""
        return np.array([0.0, 0.0, -self.gravity])

    @property
    def quad_mass_matrix(self) -> FloatArray:
        """M_Q = blockdiag(m_1 I_3, m_2 I_3, m_3 I_3) (9, 9), kg (paper, appendix)."""
        return np.diag(np.repeat(self.quad_mass, 3))

    # --- geometry -------------------------------------------------------------------

    def quad_positions(self, X: ArrayLike) -> FloatArray:
        """Quadrotor positions x_i (3, 3), m, from X = [x_p (m), C (rad)] (9,).

        Paper, Geometric Modelling: loop closure x_i = x_p + l_i u_i.
        """
        X = _array(X, (9,), "X")
        return X[:3] + self.lengths[:, None] * unit_vectors(X[3:])

    def direct_geometric_model(self, quad_pos: ArrayLike) -> FloatArray:
        """Load position x_p (3,), m, from the quadrotor positions (3, 3), m.

        Paper, Geometric Modelling: x_p = DGM(x_1, x_2, x_3), the intersection of the
        spheres of radius l_i centred on the quadrotors lying below their plane.

        Raises:
            ValueError: if the quadrotors are collinear, their plane is vertical, or the
                spheres do not meet (quadrotors too far apart for the cables).
        """
        p = _array(quad_pos, (3, 3), "quad_pos")
        r2 = self.lengths**2
        if np.linalg.norm(np.cross(p[1] - p[0], p[2] - p[0])) < SINGULAR_TOL:
            raise ValueError("DGM undefined: the quadrotor positions are collinear")
        # Trilateration frame: ex along 1->2, ey in the quadrotors' plane, ez normal.
        d = np.linalg.norm(p[1] - p[0])
        ex = (p[1] - p[0]) / d
        a = p[2] - p[0]
        i = ex @ a
        j = np.linalg.norm(a - i * ex)
        ey = (a - i * ex) / j
        ez = np.cross(ex, ey)
        if abs(ez[2]) < SINGULAR_TOL:
            raise ValueError("DGM undefined: the quadrotors' plane is vertical")
        x = (r2[0] - r2[1] + d**2) / (2.0 * d)
        y = (r2[0] - r2[2] + i**2 + j**2) / (2.0 * j) - i * x / j
        z2 = r2[0] - x**2 - y**2
        if z2 < 0.0:
            raise ValueError(
                "DGM has no solution: the spheres of radius l_i around the quadrotors do "
                "not meet (the quadrotors are too far apart for the cables)"
            )
        down = -np.sign(ez[2]) * ez
        return p[0] + x * ex + y * ey + np.sqrt(z2) * down

    def state_from_positions(
        self,
        quad_pos: ArrayLike,
        quad_vel: ArrayLike,
        load_pos: ArrayLike,
        load_vel: ArrayLike,
    ) -> tuple[FloatArray, FloatArray]:
        """Controlled state X (9,) and its rate X_dot (9,) from measured positions.

        X = [x_p, C(x_p, x_i)]. X_dot = [xdot_p, Cdot]: each cable's angle rates solve
        the paper's DKM1 row xdot_i - xdot_p = l_i udot_i, with l_i the measured
        distance. When the measurement satisfies the loop closure this equals
        J(X) xdot_Q (paper, Kinematic Modelling).

        Args:
            quad_pos: Quadrotor positions (3, 3), m.
            quad_vel: Quadrotor velocities (3, 3), m/s.
            load_pos: Load position (3,), m.
            load_vel: Load velocity (3,), m/s.

        Returns:
            X (m, rad) and X_dot (m/s, rad/s).

        Raises:
            ValueError: on a vertical cable (phi_i and its rate undefined).
        """
        quad_pos = _trailing(quad_pos, (3, 3), "quad_pos")
        quad_vel = _trailing(quad_vel, (3, 3), "quad_vel")
        load_pos = _trailing(load_pos, (3,), "load_pos")
        load_vel = _trailing(load_vel, (3,), "load_vel")
        batch = np.broadcast_shapes(quad_pos.shape[:-2], quad_vel.shape[:-2],
                                    load_pos.shape[:-1], load_vel.shape[:-1])

        def rows(x: FloatArray, tail: tuple[int, ...]) -> FloatArray:
            if x.shape != batch + tail:
                x = np.broadcast_to(x, batch + tail)
            return np.ascontiguousarray(x).reshape((-1,) + tail)

        X = np.empty(batch + (9,))
        X_dot = np.empty(batch + (9,))
        bad = acts_coordinates_rows(
            rows(quad_pos, (3, 3)), rows(quad_vel, (3, 3)), rows(load_pos, (3,)),
            rows(load_vel, (3,)), X.reshape(-1, 9), X_dot.reshape(-1, 9),
        )
        if bad >= 0:
            r = rows(quad_pos, (3, 3))[bad] - rows(load_pos, (3,))[bad]
            vertical = np.flatnonzero(np.hypot(r[:, 0], r[:, 1])
                                      < SINGULAR_TOL * np.linalg.norm(r, axis=1))
            raise ValueError(
                f"{_copy_prefix(bad, batch)}cable(s) {(vertical + 1).tolist()} vertical "
                "(sin(theta) = 0): phi is "
                "undefined and the kinematic Jacobian J is singular"
            )
        return X, X_dot

    # --- kinematics -----------------------------------------------------------------

    def jacobian_inverse(self, X: ArrayLike) -> FloatArray:
        """The paper's appendix matrix J^{-1} = d x_Q / d X (9, 9), with xdot_Q = J^{-1} Xdot.

        Paper, Kinematic Modelling (DKM1): xdot_i = xdot_p + l_i udot_i.
        """
        return self._jacobian_inverse(cable_frames(_array(X, (9,), "X")[3:]))

    def _jacobian_inverse(self, frames: CableFrames) -> FloatArray:
        J_inv = np.zeros((9, 9))
        J_inv[:, :3] = _STACKED_EYE
        for i, l_i in enumerate(self.lengths):
            J_inv[3 * i: 3 * i + 3, 3 + 2 * i] = l_i * frames.u_phi[i]
            J_inv[3 * i: 3 * i + 3, 4 + 2 * i] = l_i * frames.u_theta[i]
        return J_inv

    def jacobian(self, X: ArrayLike) -> FloatArray:
        """Kinematic Jacobian J (9, 9), Xdot = J xdot_Q, m/s and rad/s from m/s.

        Paper, Kinematic Modelling (DKM1), computed by solving J^{-1} J = I.

        Raises:
            ValueError: on a vertical cable or coplanar cables (J singular).
        """
        X = _array(X, (9,), "X")
        _check_cables_not_vertical(X[3:])
        _check_cables_not_coplanar(X[3:])
        return np.asarray(np.linalg.solve(self.jacobian_inverse(X), np.eye(9)), dtype=np.float64)

    def c(self, X: ArrayLike, X_dot: ArrayLike) -> FloatArray:
        """Velocity term c (9,), m/s^2, of xddot_Q = J^{-1} Xddot + c.

        Paper, Kinematic Modelling (DKM2): xddot_i = xddot_p + l_i uddot_i, whose
        velocity part is l_i (u_phiphi phidot^2 + u_thetatheta thetadot^2
        + 2 u_phitheta phidot thetadot).
        """
        frames = cable_frames(_array(X, (9,), "X")[3:])
        return self._c(frames, _array(X_dot, (9,), "X_dot"))

    def _c(self, frames: CableFrames, X_dot: FloatArray) -> FloatArray:
        phi_dot, theta_dot = X_dot[3::2, None], X_dot[4::2, None]
        acc = (frames.u_pp * phi_dot**2 + frames.u_tt * theta_dot**2
               + 2.0 * frames.u_pt * phi_dot * theta_dot)
        return (self.lengths[:, None] * acc).ravel()

    def b(self, X: ArrayLike, X_dot: ArrayLike) -> FloatArray:
        """Velocity term b (9,) of Xddot = J xddot_Q + b (paper, DKM2), m/s^2 and rad/s^2.

        The paper's appendix b is garbled: its per-quadrotor blocks
        ``-l_i [...] [phidot^2, thetadot^2, phidot thetadot]`` are the quadrotor-space
        term c of :meth:`c`, not a term of Xddot, and the (2, 3) entry of each 3x3
        matrix reads 0 where d2u/dphi dtheta gives -2 cos(phi) cos(theta). Derived
        here from the loop closure: xddot_Q = J^{-1} Xddot + c, hence b = -J c.

        Raises:
            ValueError: where J is singular.
        """
        return -self.jacobian(X) @ self.c(X, X_dot)

    # --- dynamics -------------------------------------------------------------------

    def _external_force(self, external_force: ArrayLike | None) -> FloatArray:
        if external_force is None:
            return np.zeros(3)
        return _array(external_force, (3,), "external_force")

    def tensions(
        self, X: ArrayLike, X_ddot: ArrayLike, external_force: ArrayLike | None = None
    ) -> FloatArray:
        """Cable tensions t (3,), N, that give the load its acceleration.

        Paper, Dynamic Modelling (payload): m_p g + W t + w_e = m_p xddot_p, so
        t = W^{-1}(m_p xddot_p - m_p g - w_e); the paper's "cable link" line
        t = -W^{-1}(m_p g + w_e) is its static case.

        Args:
            X: State (9,), m and rad.
            X_ddot: Its acceleration (9,); only xddot_p (m/s^2) matters.
            external_force: External force w_e on the load (3,), N.

        Raises:
            ValueError: when the cables are coplanar (W singular).
        """
        X = _array(X, (9,), "X")
        xdd_p = _array(X_ddot, (9,), "X_ddot")[:3]
        w = self.load_mass * (xdd_p - self.g_vec) - self._external_force(external_force)
        return wrench_matrix_inverse(unit_vectors(X[3:])) @ w

    def tension_acceleration_matrix(self, X: ArrayLike) -> FloatArray:
        """T_xddp (9, 9), kg: rows m_p u_i e_i^T W^{-1} on x_p, zero on C (paper, appendix).

        Raises:
            ValueError: when the cables are coplanar (W singular).
        """
        u = unit_vectors(_array(X, (9,), "X")[3:])
        return self._tension_acceleration_matrix(u, wrench_matrix_inverse(u))

    def _tension_acceleration_matrix(self, u: FloatArray, W_inv: FloatArray) -> FloatArray:
        T = np.zeros((9, 9))
        T[:, :3] = self.load_mass * (u[:, :, None] * W_inv[:, None, :]).reshape(9, 3)
        return T

    def tension_gravity_term(
        self, X: ArrayLike, external_force: ArrayLike | None = None
    ) -> FloatArray:
        """T_g (9,), N: blocks u_i e_i^T W^{-1}(m_p g + w_e) (paper, appendix).

        Raises:
            ValueError: when the cables are coplanar (W singular).
        """
        u = unit_vectors(_array(X, (9,), "X")[3:])
        return self._tension_gravity_term(u, wrench_matrix_inverse(u), external_force)

    def _tension_gravity_term(self, u: FloatArray, W_inv: FloatArray,
                              external_force: ArrayLike | None) -> FloatArray:
        load = self.load_mass * self.g_vec + self._external_force(external_force)
        return (u * (W_inv @ load)[:, None]).ravel()

    def dynamics_terms(
        self, X: ArrayLike, X_dot: ArrayLike, external_force: ArrayLike | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """Matrices of the inverse dynamic model f = D Xddot + G_total (paper, IDM).

        Quadrotor i: f_i v_i + m_i g - t_i u_i = m_i xddot_i; with
        xddot_Q = J^{-1} Xddot + c and the tensions of :meth:`tensions`:
        D = M_Q J^{-1} + T_xddp and G_total = M_Q (c - [g; g; g]) - T_g.

        Sign convention: the paper writes f = D Xddot - G - T_g with
        G = M_Q([g; g; g] + J^{-1} b) in its IDM, but f^d = D(...) + G in its
        controller. Here G_total = -G - T_g absorbs both signs, so f = D Xddot + G_total
        everywhere (with b = -J c, J^{-1} b = -c).

        Batched: X, X_dot (..., 9) and external_force (..., 3) (broadcast) give
        D (..., 9, 9) and G_total (..., 9), copy by copy, through the compiled closed
        form :func:`~multilift.envs.models.compiled_coordinates.acts_dynamics_terms`.

        Args:
            X: State (9,), m and rad.
            X_dot: State rate (9,), m/s and rad/s.
            external_force: External force w_e on the load (3,), N.

        Returns:
            D (9, 9) in kg (N per m/s^2; kg m per rad/s^2 on the angles) and
            G_total (9,) in N.

        Raises:
            ValueError: when the cables are coplanar (W singular), naming the copy.
        """
        batch, (X, X_dot, w_e) = self._rows(X, X_dot, external_force)
        D = np.empty((X.shape[0], 9, 9))
        G_total = np.empty((X.shape[0], 9))
        self._raise_if_coplanar(acts_dynamics_terms_rows(
            X, X_dot, w_e, self.quad_mass, self.lengths, self.load_mass, self.gravity, D,
            G_total), batch)
        return D.reshape(batch + (9, 9)), G_total.reshape(batch + (9,))

    def _rows(self, X: ArrayLike, X_dot: ArrayLike, external_force: ArrayLike | None,
              *more: ArrayLike) -> tuple[tuple[int, ...], list[FloatArray]]:
        """Batch shape and C-contiguous rows (B, 9) of X, X_dot, *more, and w_e (B, 3)."""
        given = (X, X_dot, *more)
        names = ("X", "X_dot", "X_ddot")[: len(given)]
        vectors = [_trailing(v, (9,), name) for v, name in zip(given, names, strict=True)]
        w_e = (np.zeros(3) if external_force is None
               else _trailing(external_force, (3,), "external_force"))
        batch = np.broadcast_shapes(*(v.shape[:-1] for v in vectors), w_e.shape[:-1])

        def rows(x: FloatArray) -> FloatArray:
            if x.shape[:-1] != batch:
                x = np.broadcast_to(x, batch + x.shape[-1:])
            return np.ascontiguousarray(x).reshape(-1, x.shape[-1])

        vectors.insert(2, w_e)
        return batch, [rows(v) for v in vectors]

    @staticmethod
    def _raise_if_coplanar(bad: int, batch: tuple[int, ...]) -> None:
        if bad >= 0:
            raise ValueError(
                f"{_copy_prefix(bad, batch)}cables are coplanar: the wrench matrix W is "
                "singular, so the tensions and the kinematic Jacobian J are undefined"
            )

    def inverse_dynamics(
        self,
        X: ArrayLike,
        X_dot: ArrayLike,
        X_ddot: ArrayLike,
        external_force: ArrayLike | None = None,
    ) -> FloatArray:
        """Thrust vectors f_i v_i (3, 3), N, that produce X_ddot (paper, Dynamic Modelling).

        Batched: inputs (..., 9) (external_force (..., 3)) give thrusts (..., 3, 3).

        Args:
            X: State (9,), m and rad.
            X_dot: State rate (9,), m/s and rad/s.
            X_ddot: Desired state acceleration (9,), m/s^2 and rad/s^2.
            external_force: External force w_e on the load (3,), N.

        Raises:
            ValueError: when the cables are coplanar (W singular).
        """
        batch, (X, X_dot, w_e, X_ddot) = self._rows(X, X_dot, external_force, X_ddot)
        thrust = np.empty((X.shape[0], 9))
        self._raise_if_coplanar(acts_inverse_dynamics_rows(
            X, X_dot, X_ddot, w_e, self.quad_mass, self.lengths, self.load_mass, self.gravity,
            thrust), batch)
        return thrust.reshape(batch + (3, 3))

    def forward_dynamics(
        self,
        X: ArrayLike,
        X_dot: ArrayLike,
        thrust: ArrayLike,
        external_force: ArrayLike | None = None,
    ) -> FloatArray:
        """State acceleration X_ddot (9,) under thrust vectors (3, 3), N: D^{-1}(f - G_total).

        The inverse of :meth:`inverse_dynamics` (rigid, taut cables).

        Raises:
            ValueError: on a vertical cable or coplanar cables (D singular).
        """
        X = _array(X, (9,), "X")
        _check_cables_not_vertical(X[3:])
        D, G_total = self.dynamics_terms(X, X_dot, external_force)
        X_ddot = np.linalg.solve(D, _array(thrust, (3, 3), "thrust").ravel() - G_total)
        return np.asarray(X_ddot, dtype=np.float64)
