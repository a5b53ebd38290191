"""Teams of n quadrotors, one cable each: the ACTS model for any n, and the plate's kinematics.

Numpy (the coordinates through the compiled closed form of
:mod:`~multilift.envs.models.compiled_coordinates`). The ACTS paper's model (sections
"Geometric Modelling", "Kinematic Modelling", "Dynamic Modelling") with the team size
left free: X = [x_p (3, m), phi_1, theta_1, ..., phi_n, theta_n (2n, rad)], loop closure
x_i = x_p + l_i u_i, u_i as in :mod:`multilift.envs.models.acts`.

For n > 3 the tensions that give the load its acceleration are not unique (n tensions,
3 load equations): the paper's cable link t = -W^{-1}(m_p g + w_e) (its static case of
m_p g + W t + w_e = m_p xddot_p) becomes the minimum-norm allocation

    t = W^+ (m_p xddot_p - m_p g - w_e),    W = [u_1 ... u_n] (3, n),

with W^+ the Moore-Penrose pseudo-inverse; for n = 3 it is W^{-1}. The inverse dynamic
model f = D Xddot + G_total then has D = M_Q J^{-1} + T_xddp (3n, 3 + 2n) and
G_total = M_Q (c - [g; ...; g]) - T_g, the paper's terms with W^+ in place of W^{-1}
(:meth:`PointLoadTeamModel.dynamics_terms`). For n = 2 the cables span a plane only:
W^+ gives the least-squares tensions, and a load acceleration out of that plane is not
produced (the team of two is underactuated there).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from multilift.configs.schema import SystemConfig
from multilift.envs.models.acts_geometry import SINGULAR_TOL, _copy_prefix, _trailing, cable_frames
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.compiled_coordinates import (
    acts_coordinates_rows,
    plate_coordinates_rows,
)
from multilift.envs.models.flycrane import rotation_from_euler

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class PointLoadTeamModel:
    """Nominal model of n quadrotors holding a point-mass load on n cables.

    Cable i hangs from quadrotor i. Build it with :meth:`from_config`.

    Attributes:
        quad_mass: Quadrotor masses m_i (n,), kg.
        lengths: Cable lengths l_i (n,), m.
        load_mass: Load mass m_p, kg.
        gravity: Gravity magnitude g, m/s^2 (acting along -z).
    """

    quad_mass: FloatArray
    lengths: FloatArray
    load_mass: float
    gravity: float

    def __post_init__(self) -> None:
        mass = np.array(self.quad_mass, dtype=float)
        lengths = np.array(self.lengths, dtype=float)
        if mass.ndim != 1 or mass.shape != lengths.shape or mass.size < 2:
            raise ValueError(f"quad_mass and lengths must be (n,) with n >= 2, got "
                             f"{mass.shape} and {lengths.shape}")
        for name, arr in (("quad_mass", mass), ("lengths", lengths)):
            if np.any(arr <= 0):
                raise ValueError(f"{name} must be positive, got {arr.tolist()}")
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)
        for name in ("load_mass", "gravity"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")

    @classmethod
    def from_config(cls, cfg: SystemConfig) -> PointLoadTeamModel:
        """Build from a system config: n quadrotors, n cables, a point-mass load.

        Raises:
            ValueError: if the system is not such a team.
        """
        model, order = _one_cable_each(cfg, 3, cls.__name__, "point-mass")
        return cls(quad_mass=model.quad_mass, lengths=model.lengths[order],
                   load_mass=model.load_mass, gravity=model.gravity)

    @property
    def n(self) -> int:
        """Team size n."""
        return int(self.quad_mass.size)

    @property
    def size(self) -> int:
        """Number of coordinates of X, 3 + 2n."""
        return 3 + 2 * self.n

    def quad_positions(self, X: ArrayLike) -> FloatArray:
        """Quadrotor positions x_i = x_p + l_i u_i (n, 3), m, of X (3 + 2n,) (loop closure)."""
        X = _trailing(X, (self.size,), "X")
        return X[..., None, :3] + self.lengths[:, None] * cable_frames(X[..., 3:]).u

    def state_from_positions(self, quad_pos: ArrayLike, quad_vel: ArrayLike,
                             load_pos: ArrayLike, load_vel: ArrayLike,
                             ) -> tuple[FloatArray, FloatArray]:
        """X (..., 3 + 2n) and X_dot of measured positions (m) and velocities (m/s).

        As :meth:`multilift.envs.models.acts.ACTSModel.state_from_positions`, for n cables.

        Raises:
            ValueError: on a vertical cable (phi_i undefined), naming the copy.
        """
        n = self.n
        qp = _trailing(quad_pos, (n, 3), "quad_pos")
        qv = _trailing(quad_vel, (n, 3), "quad_vel")
        lp = _trailing(load_pos, (3,), "load_pos")
        lv = _trailing(load_vel, (3,), "load_vel")
        batch = np.broadcast_shapes(qp.shape[:-2], qv.shape[:-2], lp.shape[:-1], lv.shape[:-1])

        def rows(x: FloatArray, tail: tuple[int, ...]) -> FloatArray:
            return np.ascontiguousarray(np.broadcast_to(x, batch + tail)).reshape((-1,) + tail)

        X = np.empty(batch + (self.size,))
        X_dot = np.empty(batch + (self.size,))
        bad = acts_coordinates_rows(rows(qp, (n, 3)), rows(qv, (n, 3)), rows(lp, (3,)),
                                    rows(lv, (3,)), X.reshape(-1, self.size),
                                    X_dot.reshape(-1, self.size))
        if bad >= 0:
            raise ValueError(f"{_copy_prefix(bad, batch)}a cable is vertical (sin(theta) = 0):"
                             " phi is undefined")
        return X, X_dot

    def dynamics_terms(self, X: ArrayLike, X_dot: ArrayLike,
                       external_force: ArrayLike | None = None,
                       ) -> tuple[FloatArray, FloatArray]:
        """D (..., 3n, 3 + 2n) and G_total (..., 3n) of f = D Xddot + G_total, N.

        The ACTS paper's inverse dynamic model (Dynamic Modelling) with the minimum-norm
        tensions t = W^+ (m_p xddot_p - m_p g - w_e): quadrotor i,
        f_i = m_i (xddot_i - g) + t_i u_i with xddot_i = xddot_p + l_i (u_phi phiddot_i
        + u_theta thetaddot_i) + c_i, so D = M_Q J^{-1} + T_xddp and
        G_total = M_Q (c - g) - T_g, T_xddp rows m_p u_i (W^+)_i, T_g blocks
        u_i (W^+ (m_p g + w_e))_i. Signs as in
        :meth:`multilift.envs.models.acts.ACTSModel.dynamics_terms`.

        Args:
            X: State (..., 3 + 2n), m and rad.
            X_dot: Its rate (..., 3 + 2n), m/s and rad/s.
            external_force: External force w_e on the load (..., 3), N.

        Raises:
            ValueError: when W has rank < min(n, 3) (cables on one line or, for n >= 3,
                in one plane), naming the copy.
        """
        n, k = self.n, self.size
        X = _trailing(X, (k,), "X")
        X_dot = _trailing(X_dot, (k,), "X_dot")
        w_e = np.zeros(3) if external_force is None else _trailing(external_force, (3,),
                                                                  "external_force")
        batch = np.broadcast_shapes(X.shape[:-1], X_dot.shape[:-1], w_e.shape[:-1])
        X, X_dot = np.broadcast_to(X, batch + (k,)), np.broadcast_to(X_dot, batch + (k,))
        w_e = np.broadcast_to(w_e, batch + (3,))
        fr = cable_frames(X[..., 3:])  # each (..., n, 3)
        phi_dot, theta_dot = X_dot[..., 3::2, None], X_dot[..., 4::2, None]
        lengths = self.lengths[:, None]
        c = lengths * (fr.u_pp * phi_dot**2 + fr.u_tt * theta_dot**2
                       + 2.0 * fr.u_pt * phi_dot * theta_dot)  # (..., n, 3)
        W = np.swapaxes(fr.u, -1, -2)  # (..., 3, n)
        sv = np.linalg.svd(W, compute_uv=False)
        singular = sv[..., -1] < SINGULAR_TOL
        if np.any(singular):
            where = _copy_prefix(int(np.flatnonzero(singular)[0]), batch)
            raise ValueError(f"{where}the cables' wrench matrix W is rank deficient (cables "
                             "on one line or in one plane): the tensions are undefined")
        W_pinv = np.linalg.pinv(W)  # (..., n, 3)
        m_i = self.quad_mass[:, None, None]
        D = np.zeros(batch + (n, 3, k))
        eye = np.eye(3)
        # M_Q J^{-1}: m_i [I_3, ..., l_i u_phi, l_i u_theta, ...]; T_xddp: m_p u_i (W^+)_i.
        D[..., :3] = m_i * eye + self.load_mass * fr.u[..., :, None] * W_pinv[..., :, None, :]
        for i in range(n):
            ml = self.quad_mass[i] * self.lengths[i]
            D[..., i, :, 3 + 2 * i] = ml * fr.u_phi[..., i, :]
            D[..., i, :, 4 + 2 * i] = ml * fr.u_theta[..., i, :]
        load = w_e.copy()
        load[..., 2] -= self.load_mass * self.gravity  # m_p g + w_e
        t_g = np.einsum("...ia,...a->...i", W_pinv, load)  # (..., n)
        g_vec = np.array([0.0, 0.0, -self.gravity])
        G = m_i[..., 0] * (c - g_vec) - fr.u * t_g[..., None]
        return D.reshape(batch + (3 * n, k)), G.reshape(batch + (3 * n,))

    def inverse_dynamics(self, X: ArrayLike, X_dot: ArrayLike, X_ddot: ArrayLike,
                         external_force: ArrayLike | None = None) -> FloatArray:
        """Thrust vectors f_i v_i (..., n, 3), N, that produce X_ddot (3 + 2n,).

        Raises:
            ValueError: when W is rank deficient (see :meth:`dynamics_terms`).
        """
        D, G = self.dynamics_terms(X, X_dot, external_force)
        X_ddot = _trailing(X_ddot, (self.size,), "X_ddot")
        f = np.einsum("...rc,...c->...r", D, X_ddot) + G
        return f.reshape(f.shape[:-1] + (self.n, 3))


@dataclass(frozen=True, eq=False)
class PlateTeamModel:
    """Kinematics of n quadrotors holding a rigid plate, one cable each from anchor b_i.

    Coordinates q = [p_L (3, m), eta_L (3, rad, ZYX Euler), phi_1, theta_1, ...,
    theta_n (rad)]: the load pose and the ACTS paper's angles of each cable, world frame,
    from its anchor to its quadrotor (loop closure x_i = p_L + R b_i + l_i u_i).

    Attributes:
        anchors: Anchors b_i in the load frame (n, 3), m.
        lengths: Cable lengths l_i (n,), m.
    """

    anchors: FloatArray
    lengths: FloatArray

    @classmethod
    def from_config(cls, cfg: SystemConfig) -> PlateTeamModel:
        """Build from a system config: one cable per quadrotor, a rigid load.

        Raises:
            ValueError: if the system is not such a team.
        """
        model, order = _one_cable_each(cfg, 6, cls.__name__, "rigid")
        return cls(anchors=model.anchors[order], lengths=model.lengths[order])

    @property
    def n(self) -> int:
        """Team size n."""
        return int(self.lengths.size)

    def poses(self, q: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Quadrotor positions (n, 3), load position (3,) and rotation (3, 3) of q."""
        q = _trailing(q, (6 + 2 * self.n,), "q")
        rot = rotation_from_euler(q[3:6])
        quads = q[:3] + self.anchors @ rot.T + self.lengths[:, None] * cable_frames(q[6:]).u
        return quads, np.array(q[:3]), rot

    def configuration_and_rates(
        self, quad_pos: ArrayLike, quad_vel: ArrayLike, load_pos: ArrayLike,
        load_vel: ArrayLike, load_rot: ArrayLike, load_omega: ArrayLike,
    ) -> tuple[FloatArray, FloatArray]:
        """Coordinates q (..., 6 + 2n) and q_dot of measured poses and rates (SI).

        ``load_omega`` is in the load frame. Batch dims allowed.

        Raises:
            ValueError: on a vertical cable (phi_i undefined), naming the copy.
        """
        n, k = self.n, 6 + 2 * self.n
        arrays = [_trailing(quad_pos, (n, 3), "quad_pos"),
                  _trailing(quad_vel, (n, 3), "quad_vel"),
                  _trailing(load_pos, (3,), "load_pos"), _trailing(load_vel, (3,), "load_vel"),
                  _trailing(load_rot, (3, 3), "load_rot"),
                  _trailing(load_omega, (3,), "load_omega")]
        tails = [(n, 3), (n, 3), (3,), (3,), (3, 3), (3,)]
        batch = np.broadcast_shapes(*(a.shape[: a.ndim - len(t)]
                                      for a, t in zip(arrays, tails, strict=True)))
        rows = [np.ascontiguousarray(np.broadcast_to(a, batch + t)).reshape((-1,) + t)
                for a, t in zip(arrays, tails, strict=True)]
        q, q_dot = np.empty(batch + (k,)), np.empty(batch + (k,))
        # mypy cannot count the arguments *rows stands for (numba checks them).
        bad = plate_coordinates_rows(*rows, np.ascontiguousarray(self.anchors, dtype=float),  # type: ignore[call-arg]
                                     q.reshape(-1, k), q_dot.reshape(-1, k))
        if bad >= 0:
            raise ValueError(f"{_copy_prefix(bad, batch)}a cable is vertical (sin(theta) = 0):"
                             " phi is undefined")
        return q, q_dot


def _one_cable_each(cfg: SystemConfig, dof: int, who: str,
                    load: str) -> tuple[CableSystemModel, NDArray[np.int64]]:
    """A team's cable model (one cable per quadrotor, ``dof`` load dof), cables by quadrotor.

    Raises:
        ValueError: if the system is not such a team.
    """
    model = CableSystemModel.from_config(cfg)
    if model.d != dof or model.m != model.n:
        raise ValueError(f"{who} needs one cable per quadrotor and a {load} load, got "
                         f"n={model.n}, m={model.m}, load dof d={model.d}")
    return model, np.argsort(model.cable_quad)
