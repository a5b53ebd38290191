"""Fly-Crane kinematics: three quadrotors, six cables in pairs, one rigid platform.

Numpy (q and q_dot of measured poses through the compiled closed form of
:mod:`~multilift.envs.models.compiled_coordinates`). Paper: Sanalitra et al., "Full-pose
manipulation control of a cable-suspended load with multiple UAVs under uncertainties",
eqs. (1)-(3).

Conventions:

- Configuration ``q = [p_L, eta_L, alpha]`` in R^9: load position p_L (m, world frame),
  ZYX Euler angles ``eta_L = [phi, theta, psi]`` (rad) with
  ``R_L = Rz(psi) Ry(theta) Rx(phi)`` (load frame to world), and the three cable-pair
  angles ``alpha`` (rad). ``q_dot = [v_L, eta_L_dot, alpha_dot]`` (Euler rates, not the
  angular velocity).
- Quadrotor k holds cables ``i = 2k`` and ``j = 2k + 1``, anchored at B_i and B_j in the
  load plane z_L = 0; ``e_k`` is the unit vector of B_i B_j and ``n_k = z_L x e_k``.
- ``beta_k`` is the angle at B_i between B_i B_j and B_i O_Rk, from the triangle
  (B_i, B_j, O_Rk) with sides (|B_i B_j|, l_j, l_i) by the law of cosines.
- ``alpha_k`` is the dihedral angle of the cable plane (B_i, B_j, O_Rk), turned
  right-handedly about e_k from the half-plane of the load plane on the ``n_k`` side:
  0 puts the quadrotor in the load plane on the n_k side, pi/2 straight above the line
  B_i B_j (in the load frame). With each pair ordered clockwise seen from +z_L, as in
  ``configs/flycrane.yaml``, the n_k side is the outside of the platform.
- The cable unit vectors follow :class:`~multilift.envs.models.cable_system.CableSystemModel`:
  from the anchor to the quadrotor, in the world frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from multilift.configs.schema import FlyCraneHome, PositionsHome, SystemConfig
from multilift.envs.models.compiled_coordinates import flycrane_coordinates_rows

FloatArray = NDArray[np.float64]

N_QUADS = 3
N_CABLES = 6
Q_DIM = 9
#: Slices of q: load position, Euler angles, cable-pair angles.
POS, EULER, ALPHA = slice(0, 3), slice(3, 6), slice(6, 9)
#: Indices of q that are angles (wrapped when differenced).
ANGLE_INDICES = np.arange(3, 9)

_Z_AXIS = np.array([0.0, 0.0, 1.0])
_STACKED_EYE = np.tile(np.eye(3), (N_QUADS, 1))  # d p_Rk / d p_L for each quadrotor
_AXES = np.eye(3)
_UNIT = np.eye(3, dtype=int)
_ZERO_ORDERS = np.zeros(3, dtype=int)  # R itself, as the order-0 "partial" of each factor
#: Factors of R = Rz(psi) Ry(theta) Rx(phi), left to right, as indices into eta.
_EULER_FACTOR_ORDER = (2, 1, 0)


# --------------------------------------------------------------------------- rotations


def _skew(v: FloatArray) -> FloatArray:
    """Cross-product matrix [v]x, so that [v]x w = v x w."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _copy_prefix(flat_index: int, batch: tuple[int, ...]) -> str:
    """``"copy e: "`` naming a batch element for an error message; ``""`` unbatched."""
    if not batch:
        return ""
    index = tuple(int(i) for i in np.unravel_index(flat_index, batch))
    return f"copy {index[0] if len(index) == 1 else index}: "


def _axis_rotation(axis: int, angle: ArrayLike) -> FloatArray:
    """Rotation Rx, Ry or Rz (axis 0, 1, 2) by ``angle`` (rad), scalar or (...,): (..., 3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = [(1, 2), (0, 2), (0, 1)][axis]
    out = np.zeros(np.shape(c) + (3, 3))
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    # Rx, Rz: [[c, -s], [s, c]] on (i, j); Ry: [[c, s], [-s, c]] on (x, z).
    sign = -1.0 if axis == 1 else 1.0
    out[..., i, j] = -sign * s
    out[..., j, i] = sign * s
    return out


def rotation_from_euler(eta: ArrayLike) -> FloatArray:
    """ZYX Euler angles [phi, theta, psi] (..., 3), rad, to R = Rz(psi) Ry(theta) Rx(phi)."""
    eta = np.asarray(eta, dtype=float)
    phi, theta, psi = eta[..., 0], eta[..., 1], eta[..., 2]
    return _axis_rotation(2, psi) @ _axis_rotation(1, theta) @ _axis_rotation(0, phi)


def euler_from_rotation(rot: ArrayLike) -> FloatArray:
    """Inverse of :func:`rotation_from_euler` on phi, psi in (-pi, pi], |theta| < pi/2.

    Batched: rotations (..., 3, 3) give angles (..., 3).

    Raises:
        ValueError: at the ZYX Euler singularity |theta| = pi/2 (gimbal lock), naming
            the first such copy.
    """
    r = np.asarray(rot, dtype=float)
    cos_theta = np.hypot(r[..., 0, 0], r[..., 1, 0])
    locked = cos_theta < 1e-9
    if np.any(locked):
        where = _copy_prefix(int(np.flatnonzero(locked)[0]), r.shape[:-2])
        raise ValueError(f"{where}load orientation is at the ZYX Euler singularity "
                         "theta = +-90 deg")
    phi = np.arctan2(r[..., 2, 1], r[..., 2, 2])
    psi = np.arctan2(r[..., 1, 0], r[..., 0, 0])
    return np.stack([phi, np.arctan2(-r[..., 2, 0], cos_theta), psi], axis=-1)


#: [e_a]x^k for each axis a and order k = 0, 1, 2: (axis, order, 3, 3).
_SKEW_POWERS = np.array(
    [[np.linalg.matrix_power(_skew(_AXES[a]), k) for k in range(3)] for a in range(3)]
)


def _factor_derivatives(eta: FloatArray) -> FloatArray:
    """d^k R_a / dx^k = [e_a]x^k R_a(x) of each factor R_a (R_a = exp(x [e_a]x)).

    Returns (..., axis, order, 3, 3) for axes x, y, z (angles phi, theta, psi) and
    k = 0..2, for eta (..., 3).
    """
    rots = np.stack([_axis_rotation(a, eta[..., a]) for a in range(3)], axis=-3)
    return _SKEW_POWERS @ rots[..., :, None, :, :]


def _euler_partial(factors: FloatArray, orders: FloatArray) -> FloatArray:
    """Partial derivative (..., 3, 3) of R = Rz Ry Rx of the given orders in (phi, theta, psi)."""
    out = factors[..., _EULER_FACTOR_ORDER[0], orders[_EULER_FACTOR_ORDER[0]], :, :]
    for idx in _EULER_FACTOR_ORDER[1:]:
        out = out @ factors[..., idx, orders[idx], :, :]
    return out


def _euler_first_derivatives(eta: FloatArray) -> FloatArray:
    """dR[..., m, :, :] = dR / d eta_m (..., 3, 3, 3) for eta (..., 3)."""
    factors = _factor_derivatives(eta)
    return np.stack([_euler_partial(factors, _UNIT[m]) for m in range(3)], axis=-3)


def _euler_second_derivatives(eta: FloatArray) -> FloatArray:
    """ddR[m, n] = d^2 R / d eta_m d eta_n (3, 3, 3, 3)."""
    factors = _factor_derivatives(eta)
    return np.stack([
        np.stack([_euler_partial(factors, _UNIT[m] + _UNIT[n]) for n in range(3)])
        for m in range(3)
    ])


# ------------------------------------------------------------------------------ model


class Singularity(NamedTuple):
    """Distance of a configuration from the singular set of J(q).

    Attributes:
        sigma_min: Smallest singular value of J(q) (iota of eq. (13) is its lower bound).
        sigma_max: Largest singular value of J(q).
        singular: True when sigma_min < threshold.
    """

    sigma_min: float
    sigma_max: float
    singular: bool


def _as_vector(x: ArrayLike, size: int, name: str) -> FloatArray:
    arr = np.asarray(x, dtype=float)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be {size} finite numbers, got shape {arr.shape}")
    return arr


def _as_vectors(x: ArrayLike, size: int, name: str) -> FloatArray:
    """Like :func:`_as_vector` with leading batch dimensions allowed: (..., size)."""
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != size or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be {size} finite numbers (or a batch (..., {size})), "
                         f"got shape {arr.shape}")
    return arr


def _pair_beta(base: float, l_i: float, l_j: float, k: int) -> float:
    """Angle beta_k at B_i of the triangle (B_i, B_j, O_Rk), law of cosines (rad)."""
    if not abs(l_i - l_j) < base < l_i + l_j:
        raise ValueError(
            f"cable pair {k}: anchors {base:.4g} m apart and cables {l_i:.4g} m, {l_j:.4g} m "
            "do not form a triangle (need |l_i - l_j| < |B_i B_j| < l_i + l_j)"
        )
    return float(np.arccos((l_i**2 + base**2 - l_j**2) / (2.0 * l_i * base)))


@dataclass(frozen=True, eq=False)
class FlyCraneModel:
    """Kinematic model p_R = f(q) of the Fly-Crane, eqs. (1)-(3) of the paper.

    Attributes:
        anchors: Cable anchors B_1..B_6 in the load frame (6, 3), m, all with z = 0;
            cables 2k and 2k + 1 hang from quadrotor k.
        lengths: Cable lengths l_1..l_6 (6,), m.
        q_home: Home configuration (9,) from the config; built without one, the load
            level at the origin with vertical cable planes (alpha = pi/2).
    """

    anchors: FloatArray
    lengths: FloatArray
    q_home: FloatArray = field(default_factory=lambda: np.r_[np.zeros(6), np.full(3, np.pi / 2)])
    _base: FloatArray = field(init=False, repr=False, compare=False)
    _n: FloatArray = field(init=False, repr=False, compare=False)
    _foot: FloatArray = field(init=False, repr=False, compare=False)
    _height: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        anchors = np.array(self.anchors, dtype=float)
        lengths = np.array(self.lengths, dtype=float)
        if anchors.shape != (N_CABLES, 3) or not np.all(np.isfinite(anchors)):
            raise ValueError(f"anchors must be (6, 3) finite, got shape {anchors.shape}")
        if np.any(np.abs(anchors[:, 2]) > 1e-9):
            raise ValueError("anchors must lie in the load plane z_L = 0 (Fly-Crane model)")
        if lengths.shape != (N_CABLES,) or not np.all(np.isfinite(lengths) & (lengths > 0)):
            raise ValueError(f"lengths must be 6 positive cable lengths, got {lengths!r}")
        base_i, base_j = anchors[0::2], anchors[1::2]
        chord = base_j - base_i
        dist = np.linalg.norm(chord, axis=1)
        betas = np.array(
            [_pair_beta(dist[k], lengths[2 * k], lengths[2 * k + 1], k) for k in range(N_QUADS)]
        )
        e = chord / dist[:, None]
        l_i = lengths[0::2]
        object.__setattr__(self, "anchors", anchors)
        object.__setattr__(self, "lengths", lengths)
        object.__setattr__(self, "q_home", _as_vector(self.q_home, Q_DIM, "q_home"))
        object.__setattr__(self, "_base", base_i)
        object.__setattr__(self, "_n", np.cross(_Z_AXIS, e))
        # Foot of the altitude from O_Rk onto B_i B_j, and the altitude h_k (m).
        object.__setattr__(self, "_foot", base_i + (l_i * np.cos(betas))[:, None] * e)
        object.__setattr__(self, "_height", l_i * np.sin(betas))

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_config(cls, cfg: SystemConfig) -> FlyCraneModel:
        """Build the nominal model from the config that also builds the simulator.

        Raises:
            ValueError: if the config is not a Fly-Crane (3 quadrotors, 6 cables in pairs
                2k, 2k + 1 on quadrotor k, rigid load, planar anchors, feasible pairs).
        """
        quads = [c.quadrotor for c in cfg.cables]
        if cfg.n_quadrotors != N_QUADS or quads != [0, 0, 1, 1, 2, 2]:
            raise ValueError(
                "a Fly-Crane needs n_quadrotors = 3 and cables[2k], cables[2k+1] on "
                f"quadrotor k; got n_quadrotors={cfg.n_quadrotors}, cable quadrotors={quads}"
            )
        if cfg.load.type != "rigid_body":
            raise ValueError(f"a Fly-Crane needs load.type = rigid_body, got {cfg.load.type}")
        model = cls(
            anchors=np.array([c.anchor for c in cfg.cables], dtype=float),
            lengths=np.array([c.length for c in cfg.cables], dtype=float),
        )
        return replace(model, q_home=model.home_configuration(cfg))

    def home_configuration(self, cfg: SystemConfig) -> FloatArray:
        """Configuration q (9,) of ``cfg.home`` (``flycrane`` or ``positions`` kind).

        Raises:
            ValueError: for a home kind that does not describe a Fly-Crane.
        """
        home = cfg.home
        if isinstance(home, FlyCraneHome):
            angles = np.deg2rad(np.concatenate([home.load_euler_deg, home.alpha_deg]))
            return np.concatenate([home.load_position, angles])
        if isinstance(home, PositionsHome):
            rot = rotation_from_euler(np.deg2rad(home.load_euler_deg))
            return self.configuration_from_poses(home.quad_positions, home.load_position, rot)
        raise ValueError(f"home.kind={home.kind!r} does not describe a Fly-Crane")

    def with_cable_length_scale(self, scale: float | ArrayLike) -> FlyCraneModel:
        """Copy with every cable length multiplied by ``scale`` (scalar or (6,))."""
        return replace(self, lengths=self.lengths * np.asarray(scale, dtype=float))

    def with_parameters(
        self, anchors: ArrayLike | None = None, lengths: ArrayLike | None = None
    ) -> FlyCraneModel:
        """Copy with other anchors (6, 3) in m and/or cable lengths (6,) in m."""
        return replace(
            self,
            anchors=self.anchors if anchors is None else np.asarray(anchors, dtype=float),
            lengths=self.lengths if lengths is None else np.asarray(lengths, dtype=float),
        )

    # -------------------------------------------------------------------- kinematics

    def _pair_points(self, alpha: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Quadrotor points ^P p_Rk in the load frame and their alpha derivatives (..., 3, 3).

        Eq. (1): ^P p_Rk = b_i + l_i R_e(alpha) R_z(beta) e = foot + h (cos a n + sin a z).
        """
        ca, sa = np.cos(alpha)[..., None], np.sin(alpha)[..., None]
        h = self._height[:, None]
        radial = ca * self._n + sa * _Z_AXIS
        points = self._foot + h * radial
        d_points = h * (-sa * self._n + ca * _Z_AXIS)
        return points, d_points, -h * radial

    def forward_kinematics(self, q: ArrayLike) -> FloatArray:
        """Quadrotor positions p_R = f(q) (3, 3), m, world frame; eqs. (1)-(2).

        Row k is quadrotor k (the paper's O_R1, O_R3, O_R5).
        """
        q = _as_vector(q, Q_DIM, "q")
        points, _, _ = self._pair_points(q[ALPHA])
        return q[POS] + points @ rotation_from_euler(q[EULER]).T

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """Analytic Jacobian J(q) = df/dq (9, 9) of eq. (3); rows grouped by quadrotor.

        Batched: q (..., 9) gives J (..., 9, 9), copy by copy.
        """
        q = _as_vectors(q, Q_DIM, "q")
        batch = q.shape[:-1]
        factors = _factor_derivatives(q[..., EULER])
        rot = _euler_partial(factors, _ZERO_ORDERS)
        d_rot = np.stack([_euler_partial(factors, _UNIT[m]) for m in range(3)], axis=-3)
        points, d_points, _ = self._pair_points(q[..., ALPHA])
        jac = np.zeros(batch + (Q_DIM, Q_DIM))
        jac[..., :, POS] = _STACKED_EYE
        # Rows of quadrotor k: dR/d eta_m p_k on the Euler columns, R dp_k/d alpha_k.
        # euler[..., m, k, a] = (dR/d eta_m p_k)_a, moved to [..., k, a, m].
        euler = points[..., None, :, :] @ np.swapaxes(d_rot, -1, -2)
        jac[..., :, EULER] = np.moveaxis(euler, -3, -1).reshape(batch + (Q_DIM, 3))
        moving = d_points @ np.swapaxes(rot, -1, -2)
        for k in range(N_QUADS):
            jac[..., 3 * k: 3 * k + 3, 6 + k] = moving[..., k, :]
        return jac

    def jacobian_dot(self, q: ArrayLike, q_dot: ArrayLike) -> FloatArray:
        """Time derivative J_dot(q, q_dot) = sum_n dJ/dq_n q_dot_n (9, 9)."""
        q = _as_vector(q, Q_DIM, "q")
        q_dot = _as_vector(q_dot, Q_DIM, "q_dot")
        eta_dot, alpha_dot = q_dot[EULER], q_dot[ALPHA]
        rot = rotation_from_euler(q[EULER])
        d_rot = _euler_first_derivatives(q[EULER])
        dd_rot = _euler_second_derivatives(q[EULER])
        points, d_points, dd_points = self._pair_points(q[ALPHA])
        rot_dot = np.einsum("nab,n->ab", d_rot, eta_dot)
        d_rot_dot = np.einsum("mnab,n->mab", dd_rot, eta_dot)
        jac_dot = np.zeros((Q_DIM, Q_DIM))
        for k in range(N_QUADS):
            rows = slice(3 * k, 3 * k + 3)
            jac_dot[rows, EULER] = (d_rot_dot @ points[k] + alpha_dot[k] * d_rot @ d_points[k]).T
            jac_dot[rows, 6 + k] = rot_dot @ d_points[k] + alpha_dot[k] * rot @ dd_points[k]
        return jac_dot

    def configuration_from_poses(
        self, quad_pos: ArrayLike, load_pos: ArrayLike, load_rot: ArrayLike
    ) -> FloatArray:
        """Invert (2): the configuration q (9,) of measured poses; batch dims allowed.

        eta_L comes from R_L (ZYX); alpha_k is the dihedral angle between the load plane
        and the plane through B_i, B_j and the quadrotor, in (-pi, pi]. It is the exact
        inverse of :meth:`forward_kinematics` for |theta| < pi/2, phi, psi, alpha in
        (-pi, pi]. Measured quadrotors need not be at the model's cable lengths (a
        perturbed or slack system): only the plane through B_i B_j is used.

        Args:
            quad_pos: Quadrotor positions (3, 3) or (..., 3, 3), m, world frame.
            load_pos: Load position (3,) or (..., 3), m, world frame.
            load_rot: Load rotation matrix (3, 3) or (..., 3, 3), load frame to world.

        Returns:
            q (..., 9), m and rad, for the inputs' common batch shape.

        Raises:
            ValueError: on bad shapes, a non-rotation matrix, the Euler singularity, or
                a quadrotor on the line of its two anchors (alpha undefined); batched,
                naming the first offending copy.
        """
        quads = np.asarray(quad_pos, dtype=float)
        if quads.shape[quads.ndim - 2:] != (N_QUADS, 3) or not np.all(np.isfinite(quads)):
            raise ValueError(f"quad_pos must be (3, 3) finite, got shape {quads.shape}")
        p_load = _as_vectors(load_pos, 3, "load_pos")
        rot = np.asarray(load_rot, dtype=float)
        if rot.shape[rot.ndim - 2:] != (3, 3):
            raise ValueError("load_rot must be a 3x3 rotation matrix")
        batch = np.broadcast_shapes(quads.shape[:-2], p_load.shape[:-1], rot.shape[:-2])
        if rot.shape[:-2] != batch:
            rot = np.broadcast_to(rot, batch + (3, 3))
        not_rot = ~(np.abs(np.swapaxes(rot, -1, -2) @ rot - _AXES).max(axis=(-2, -1)) <= 1e-6)
        if np.any(not_rot):
            where = _copy_prefix(int(np.flatnonzero(not_rot)[0]), batch)
            raise ValueError(f"{where}load_rot must be a 3x3 rotation matrix")
        improper = np.linalg.det(rot) <= 0
        if np.any(improper):
            where = _copy_prefix(int(np.flatnonzero(improper)[0]), batch)
            raise ValueError(f"{where}load_rot must be a proper rotation (det = +1)")
        if p_load.shape[:-1] != batch:
            p_load = np.broadcast_to(p_load, batch + (3,))
        # R^T (p_R - p_L) - b_i, load frame.
        rel = (quads - p_load[..., None, :]) @ rot - self._base
        across, up = np.sum(rel * self._n, axis=-1), rel[..., 2]
        off_line = (np.hypot(across, up) / self._height).reshape(-1, N_QUADS)
        if np.any(off_line < 1e-9):
            first = int(np.flatnonzero(np.any(off_line < 1e-9, axis=1))[0])
            k = int(np.argmin(off_line[first]))
            raise ValueError(f"{_copy_prefix(first, batch)}quadrotor {k} lies on the line of "
                             "its anchors: alpha undefined")
        alpha = np.arctan2(up, across)
        return np.concatenate([p_load, euler_from_rotation(rot), alpha], axis=-1)

    def configuration_and_rates(
        self,
        quad_pos: ArrayLike,
        quad_vel: ArrayLike,
        load_pos: ArrayLike,
        load_vel: ArrayLike,
        load_rot: ArrayLike,
        load_omega: ArrayLike,
    ) -> tuple[FloatArray, FloatArray]:
        """Q and q_dot (..., 9) of measured poses and velocities; batch dims allowed.

        q is that of :meth:`configuration_from_poses` (without its input checks: ``load_rot``
        must be a rotation). q_dot = [v_L, eta_dot, alpha_dot] in closed form: eta_dot from
        the body angular velocity through the ZYX rate map, alpha_dot from the derivative
        of alpha = atan2(up, across) with d/dt R^T r = R^T r_dot - w x R^T r. It equals
        J(q)^-1 v_R whenever the measurement satisfies the kinematics (tested), without a
        9x9 solve.

        Args:
            quad_pos: Quadrotor positions (..., 3, 3), m, world frame.
            quad_vel: Quadrotor velocities (..., 3, 3), m/s.
            load_pos: Load position (..., 3), m.
            load_vel: Load velocity (..., 3), m/s.
            load_rot: Load rotation matrices (..., 3, 3), load frame to world.
            load_omega: Load angular velocity in the load frame (..., 3), rad/s.
        """
        parts = {
            "quad_pos": (quad_pos, (3, 3)), "quad_vel": (quad_vel, (3, 3)),
            "load_pos": (load_pos, (3,)), "load_vel": (load_vel, (3,)),
            "load_rot": (load_rot, (3, 3)), "load_omega": (load_omega, (3,)),
        }
        arrays = {k: np.asarray(v, dtype=float) for k, (v, _) in parts.items()}
        for key, (_, tail) in parts.items():
            if arrays[key].shape[arrays[key].ndim - len(tail):] != tail:
                raise ValueError(f"{key} must have shape (..., {', '.join(map(str, tail))}), "
                                 f"got {arrays[key].shape}")
        batch = np.broadcast_shapes(*(arrays[k].shape[:arrays[k].ndim - len(t)]
                                      for k, (_, t) in parts.items()))
        rows = [np.ascontiguousarray(
            arrays[k] if arrays[k].shape == batch + t else np.broadcast_to(arrays[k], batch + t)
        ).reshape((-1,) + t) for k, (_, t) in parts.items()]
        q = np.empty(batch + (Q_DIM,))
        q_dot = np.empty(batch + (Q_DIM,))
        # mypy cannot count the arguments *rows stands for (numba checks them).
        flycrane_coordinates_rows(*rows, self._base, self._n, q.reshape(-1, Q_DIM),  # type: ignore[call-arg]
                                  q_dot.reshape(-1, Q_DIM))
        return q, q_dot

    def singularity_measure(self, q: ArrayLike, threshold: float = 1e-3) -> Singularity:
        """Smallest and largest singular values of J(q), and whether it is singular.

        Args:
            q: Configuration (9,).
            threshold: sigma_min below which J(q) counts as singular (J mixes m/m and
                m/rad columns; at the shipped home sigma_min is about 0.53).
        """
        sv = np.linalg.svd(self.jacobian(q), compute_uv=False)
        return Singularity(float(sv[-1]), float(sv[0]), bool(sv[-1] < threshold))

    def cable_directions(self, q: ArrayLike) -> FloatArray:
        """Unit vectors u_j from each anchor to its quadrotor (6, 3), world frame.

        The same convention as :meth:`CableSystemModel.cable_directions`.
        """
        q = _as_vector(q, Q_DIM, "q")
        rot = rotation_from_euler(q[EULER])
        quads = self.forward_kinematics(q)[np.repeat(np.arange(N_QUADS), 2)]
        vec = quads - (q[POS] + self.anchors @ rot.T)
        return vec / np.linalg.norm(vec, axis=1, keepdims=True)
