"""General cable-system model: n quadrotors, m cables (n <= m <= 2n), one load.

Pure numpy. Conventions (ACTS paper, "Dynamics of Platform and Quadrotor"):

- ``u_j`` is the unit vector of cable j, pointing from its load anchor to its quadrotor,
  so a cable in tension ``t_j >= 0`` pulls the load along ``+u_j`` and the quadrotor
  along ``-u_j``.
- ``b_j`` is the anchor of cable j relative to the load centre, in the world frame.
- Load:       W t + m_p g + w_e = m_p xdd_p,  W = [u_1 .. u_m; b_1 x u_1 .. b_m x u_m]
- Quadrotor:  f_i v_i + m_i g - sum_{j on i} t_j u_j = m_i xdd_i
- Gravity ``g = [0, 0, -g]``.

A point-mass load has wrench dimension d = 3 (only the top block of W); a rigid load d = 6.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from multilift.configs.schema import SystemConfig

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class CableSystemModel:
    """Nominal analytic model of a cable system, built from a :class:`SystemConfig`.

    Attributes:
        n: Number of quadrotors.
        m: Number of cables.
        d: Wrench dimension of the load (3 point mass, 6 rigid body).
        quad_mass: Quadrotor masses (n,), kg.
        max_thrust: Maximum total thrust of each quadrotor (n,), N.
        min_thrust: Minimum total thrust of each quadrotor (n,), N.
        cable_quad: Index of the quadrotor each cable hangs from (m,).
        anchors: Cable anchors in the load frame (m, 3), m.
        lengths: Cable lengths (m,), m.
        load_mass: Load mass, kg.
        load_inertia: Principal inertia of the load (3,), kg m^2.
        gravity: Gravity magnitude, m/s^2.
    """

    n: int
    m: int
    d: int
    quad_mass: FloatArray
    max_thrust: FloatArray
    min_thrust: FloatArray
    cable_quad: NDArray[np.int64]
    anchors: FloatArray
    lengths: FloatArray
    load_mass: float
    load_inertia: FloatArray
    gravity: float

    @classmethod
    def from_config(cls, cfg: SystemConfig) -> CableSystemModel:
        """Build the nominal model from the same config that builds the simulator."""
        q = cfg.quadrotor
        n = cfg.n_quadrotors
        return cls(
            n=n,
            m=cfg.m_cables,
            d=cfg.load_dof,
            quad_mass=np.full(n, q.mass),
            max_thrust=np.full(n, q.max_thrust),
            min_thrust=np.full(n, q.min_thrust),
            cable_quad=np.array([c.quadrotor for c in cfg.cables], dtype=np.int64),
            anchors=np.array([c.anchor for c in cfg.cables], dtype=float),
            lengths=np.array([c.length for c in cfg.cables], dtype=float),
            load_mass=cfg.load.mass,
            load_inertia=np.array(cfg.load.inertia, dtype=float),
            gravity=cfg.physics.gravity,
        )

    @property
    def g_vec(self) -> FloatArray:
        """Gravity vector [0, 0, -g] (m/s^2)."""
        return np.array([0.0, 0.0, -self.gravity])

    @property
    def coupled(self) -> bool:
        """True when some quadrotor holds two cables (coupled tensions)."""
        return bool(np.bincount(self.cable_quad, minlength=self.n).max() > 1)

    def anchor_offsets(self, load_rot: ArrayLike | None = None) -> FloatArray:
        """Anchors relative to the load centre in the world frame, b_j (m, 3)."""
        if load_rot is None:
            return self.anchors.copy()
        return self.anchors @ np.asarray(load_rot).T

    def cable_vectors(
        self,
        quad_pos: ArrayLike,
        load_pos: ArrayLike,
        load_rot: ArrayLike | None = None,
    ) -> FloatArray:
        """Vectors from each anchor to its quadrotor (m, 3), m."""
        anchors_world = np.asarray(load_pos) + self.anchor_offsets(load_rot)
        return np.asarray(quad_pos)[self.cable_quad] - anchors_world

    def cable_directions(
        self,
        quad_pos: ArrayLike,
        load_pos: ArrayLike,
        load_rot: ArrayLike | None = None,
    ) -> FloatArray:
        """Unit vectors u_j from anchor to quadrotor (m, 3)."""
        vec = self.cable_vectors(quad_pos, load_pos, load_rot)
        return vec / np.linalg.norm(vec, axis=1, keepdims=True)

    def wrench_matrix(self, u: ArrayLike, load_rot: ArrayLike | None = None) -> FloatArray:
        """Wrench matrix W (d, m): W = [u; b x u] (ACTS paper, load dynamics)."""
        u = np.asarray(u, dtype=float)
        if self.d == 3:
            return u.T.copy()
        b = self.anchor_offsets(load_rot)
        return np.vstack([u.T, np.cross(b, u).T])

    def required_wrench(
        self,
        load_acc: ArrayLike | None = None,
        external_wrench: ArrayLike | None = None,
        load_ang_acc: ArrayLike | None = None,
    ) -> FloatArray:
        """Wrench the cables must apply, W t = m_p (xdd_p - g) - w_e (d,).

        Args:
            load_acc: Load acceleration xdd_p (3,), m/s^2; zero for statics.
            external_wrench: External wrench w_e on the load (d,), N (and N m).
            load_ang_acc: Angular acceleration (3,), rad/s^2, rigid loads only
                (gyroscopic terms neglected).
        """
        acc = np.zeros(3) if load_acc is None else np.asarray(load_acc, dtype=float)
        w = np.zeros(self.d)
        w[:3] = self.load_mass * (acc - self.g_vec)
        if self.d == 6 and load_ang_acc is not None:
            w[3:] = self.load_inertia * np.asarray(load_ang_acc, dtype=float)
        if external_wrench is not None:
            w -= np.asarray(external_wrench, dtype=float)[: self.d]
        return w

    def static_tensions(
        self,
        u: FloatArray,
        load_rot: FloatArray | None = None,
        load_acc: FloatArray | None = None,
        external_wrench: FloatArray | None = None,
    ) -> FloatArray:
        """Cable tensions that hold the load, t = W^+ w_required (m,), N.

        For m = d this is the unique solution t = -W^{-1}(m_p g + w_e) of the paper; for
        m > d it is the minimum-norm solution. A singular W raises ``ValueError``.
        """
        W = self.wrench_matrix(u, load_rot)
        w = self.required_wrench(load_acc, external_wrench)
        if np.linalg.matrix_rank(W) < self.d:
            raise ValueError("wrench matrix W is rank deficient: configuration is singular")
        return np.asarray(np.linalg.lstsq(W, w, rcond=None)[0], dtype=np.float64)

    def thrust_vectors(
        self,
        tensions: ArrayLike,
        u: ArrayLike,
        quad_acc: ArrayLike | None = None,
    ) -> FloatArray:
        """Thrust vectors f_i v_i = m_i (xdd_i - g) + sum_{j on i} t_j u_j (n, 3), N."""
        acc = np.zeros((self.n, 3)) if quad_acc is None else np.asarray(quad_acc)
        f = self.quad_mass[:, None] * (acc - self.g_vec)
        np.add.at(f, self.cable_quad, np.asarray(tensions)[:, None] * np.asarray(u))
        return f

    def max_tensions(self, u: FloatArray) -> FloatArray:
        """Uncoupled tension bound t_bar_j from the thrust constraint (m,), N.

        Paper (uncoupled tension ACTS): t_bar = m_i g^T u + sqrt(f_bar^2 + m_i^2 g^2 (u_z^2 - 1)),
        with g = [0, 0, -g], i.e. the largest t with ||t u - m_i g|| <= f_bar. Where the
        square root is imaginary (f_bar < m_i g sin(theta)) the quadrotor cannot hold
        its own weight at that cable angle and the bound is returned as NaN.
        """
        if self.coupled:
            raise ValueError(
                "max_tensions is for uncoupled systems; use multilift.envs.models.wrench "
                "for coupled tension spaces"
            )
        u = np.asarray(u, dtype=float)
        mi = self.quad_mass[self.cable_quad]
        fbar = self.max_thrust[self.cable_quad]
        g = self.gravity
        gtu = -g * u[:, 2]
        disc = fbar**2 + mi**2 * g**2 * (u[:, 2] ** 2 - 1.0)
        with np.errstate(invalid="ignore"):
            return np.where(disc >= 0, mi * gtu + np.sqrt(np.maximum(disc, 0.0)), np.nan)
