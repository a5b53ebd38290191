"""Bearing-rigidity gradient formation controller (Schiano et al. 2016), numpy only.

Agents are kinematic: p_i_dot = v_i (world frame, m/s), psi_i_dot = w_i (rad/s). The control
is the gradient flow of the bearing error J = 1/2 sum_ij |beta_ij - beta*_ij|^2 with the
bearing rigidity matrix B of :mod:`multilift.envs.models.bearing`:

    q_dot = -k grad J = -k B^T (beta - beta*) = k B^T beta*,                       (S16-15)

since B^T beta = 0 (P_ij beta_ij = 0 and (e3 x beta_ij) . beta_ij = 0). Block by block,
with P(x) = I - x x^T, g_ij = R_i beta_ij and the measured bearings in agent i's frame:

    v_i = k_v [ sum_{(i,j)} -R_i P(beta_ij) beta*_ij / d_ij
              + sum_{(k,i)}  R_k P(beta_ki) beta*_ki / d_ki ],                       (a)
    w_i = k_w  sum_{(i,j)} e3 . (beta*_ij x beta_ij).                                (b)

(R_i P(beta) = P(g) R_i.) Term (a) for an incoming edge (k, i) is computed by agent k in its
frame and sent to agent i (one-hop communication), as in Schiano et al. Both forms keep the
centroid and the scale: sum_i v_i = 0 and sum_i p_i . v_i = sum p_ij . (...) = 0, because
every edge term is orthogonal to p_ij and enters with opposite signs at i and j.

With the ranges d_ij, (a)-(b) is exactly -k grad J (tested against B^T (beta - beta*)), so J
decreases along the flow. Without them (the 1/d_ij weights set to 1, the bearing-only law
of Zhao and Zelazo 2016) it is no gradient on a directed graph: measured on the sparse
``previous_two`` graph, the bearing error fell to 0.04 and then grew again. That graph is
also minimally rigid and badly conditioned (the smallest non-zero singular value of B,
relative to the largest, 0.006-0.05 at n = 4-8 against 0.2-0.35 for the complete graph),
so even the true gradient crawls there (rate k sigma_min^2). The env therefore gives each
agent its ranges, :class:`BearingGradient` uses the gradient law, and the shipped graphs
are ``cyclic`` with three neighbours (or complete).

:class:`BearingGradient` is the registered baseline (``bearing-gradient``): it reads the
env's measurement (bearings seen, ranges, own yaw and position) and reference (desired
bearings, manoeuvre) and adds the manoeuvre's kernel velocities (paper, eq. 3).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from multilift.configs.formation_schema import FormationConfig
from multilift.controllers.base import Controller, Measurement
from multilift.controllers.formation_gains import BearingGradientGains, resolve_gains
from multilift.envs.models.bearing import check_edges, kernel_velocities
from multilift.envs.models.formation import FormationModel, FormationReference

FloatArray = NDArray[np.float64]
_E3 = np.array([0.0, 0.0, 1.0])


class BearingGradientController:
    """Velocity and yaw-rate commands from measured and desired bearings.

    Args:
        n_agents: number of agents n.
        edges: directed sensing edges (m, 2); (i, j) means agent i measures agent j.
        gain_velocity: k_v of eq. (a), m/s per unit bearing error (scaled by 1/d when
            distances are given, then 1/s).
        gain_yaw: k_w of eq. (b), rad/s per unit bearing error.
        max_speed: optional bound (m/s) on each agent's speed; the command is scaled down.
        max_yaw_rate: optional bound (rad/s) on each agent's |yaw rate|; clipped.
        frame: ``"world"`` (v in the world frame) or ``"body"`` (v in agent i's yaw frame,
            R_i^T v_i).
    """

    def __init__(self, n_agents: int, edges: ArrayLike, gain_velocity: float = 1.0,
                 gain_yaw: float = 1.0, max_speed: float | None = None,
                 max_yaw_rate: float | None = None, frame: str = "world") -> None:
        if n_agents < 2:
            raise ValueError(f"n_agents must be >= 2, got {n_agents}")
        if frame not in ("world", "body"):
            raise ValueError(f"frame must be 'world' or 'body', got {frame!r}")
        for name, val in (("gain_velocity", gain_velocity), ("gain_yaw", gain_yaw),
                          ("max_speed", max_speed), ("max_yaw_rate", max_yaw_rate)):
            if val is not None and not (np.isfinite(val) and val > 0):
                raise ValueError(f"{name} must be a positive finite number, got {val!r}")
        self.n_agents = int(n_agents)
        self.edges = check_edges(edges, self.n_agents)
        self.gain_velocity = float(gain_velocity)
        self.gain_yaw = float(gain_yaw)
        self.max_speed = max_speed
        self.max_yaw_rate = max_yaw_rate
        self.frame = frame

    def compute(self, measured: ArrayLike, desired: ArrayLike, yaws: ArrayLike,
                distances: ArrayLike | None = None) -> FloatArray:
        """Per-agent commands (n, 4): (v_x, v_y, v_z) in m/s and the yaw rate in rad/s.

        Args:
            measured: measured bearings (m, 3), row k in the frame of edge k's observer.
            desired: desired bearings beta* (m, 3), same layout.
            yaws: agent yaws (n,), rad: each agent's own heading, used only to express the
                edge terms in the world frame (or the receiver's frame).
            distances: optional edge distances d_ij (m,), m; None gives the bearing-only law.

        Returns:
            Commands (n, 4): velocity (world or body frame, per ``frame``) and yaw rate.
        """
        m = self.edges.shape[0]
        beta = np.asarray(measured, dtype=float)
        beta_d = np.asarray(desired, dtype=float)
        psi = np.asarray(yaws, dtype=float)
        if beta.shape != (m, 3) or beta_d.shape != (m, 3):
            raise ValueError(f"measured and desired bearings must be ({m}, 3), got "
                             f"{beta.shape} and {beta_d.shape}")
        if psi.shape != (self.n_agents,):
            raise ValueError(f"yaws must be ({self.n_agents},), got {psi.shape}")
        weight = np.ones(m)
        if distances is not None:
            dist = np.asarray(distances, dtype=float)
            if dist.shape != (m,) or not np.all(dist >= 0):
                raise ValueError(f"distances must be ({m},) >= 0, got {dist!r}")
            weight = np.where(dist > 0, 1.0 / np.maximum(dist, 1e-12), 0.0)  # 0: not seen
        # Edge term in the observer's frame: P(beta_ij) beta*_ij / d_ij (eq. a).
        term = beta_d - beta * np.sum(beta * beta_d, axis=1, keepdims=True)
        term *= weight[:, None]
        obs, tgt = self.edges[:, 0], self.edges[:, 1]
        c, s = np.cos(psi[obs]), np.sin(psi[obs])
        world = np.stack([c * term[:, 0] - s * term[:, 1], s * term[:, 0] + c * term[:, 1],
                          term[:, 2]], axis=1)  # R_i (P beta*) : observer frame -> world
        vel = np.zeros((self.n_agents, 3))
        np.add.at(vel, obs, -world)
        np.add.at(vel, tgt, world)
        vel *= self.gain_velocity
        # Yaw rate (eq. b): w_i = k_w sum_{(i,j)} e3 . (beta*_ij x beta_ij).
        yaw_rate = np.zeros(self.n_agents)
        np.add.at(yaw_rate, obs, np.cross(beta_d, beta) @ _E3)
        yaw_rate *= self.gain_yaw
        if self.max_speed is not None:
            speed = np.linalg.norm(vel, axis=1)
            vel *= np.minimum(1.0, self.max_speed / np.maximum(speed, 1e-300))[:, None]
        if self.max_yaw_rate is not None:
            yaw_rate = np.clip(yaw_rate, -self.max_yaw_rate, self.max_yaw_rate)
        if self.frame == "body":
            c, s = np.cos(psi), np.sin(psi)
            vel = np.stack([c * vel[:, 0] + s * vel[:, 1], -s * vel[:, 0] + c * vel[:, 1],
                            vel[:, 2]], axis=1)
        return np.concatenate([vel, yaw_rate[:, None]], axis=1)


class BearingGradient(Controller):
    """The registered ``bearing-gradient`` baseline: eq. (a)-(b) plus the manoeuvre.

    Outputs (n, 4): v* (world frame, m/s, norm at most ``max_speed``) and the yaw rate
    (rad/s) of the ``velocity`` level. Bearings not seen (outside the camera's field of
    view) drop out of the sums.

    Args:
        model: The formation's nominal model.
        gains: The gains.
    """

    action_level = "velocity"

    def __init__(self, model: FormationModel, gains: BearingGradientGains) -> None:
        self.model, self.gains = model, gains
        self.law = BearingGradientController(
            model.n, model.edges, gains.gain_velocity, gains.gain_yaw,
            max_speed=model.max_speed, max_yaw_rate=model.max_yaw_rate)

    @classmethod
    def from_config(cls, cfg: FormationConfig,
                    gains: Mapping[str, Any] | None = None) -> BearingGradient:
        """Build from a formation config and gain overrides (else the shipped gains)."""
        return cls(FormationModel.from_config(cfg),
                   resolve_gains("bearing-gradient", BearingGradientGains, gains))

    def compute(  # type: ignore[override]  # a formation's reference, not a trajectory's
        self, measurement: Measurement, reference: FormationReference
    ) -> FloatArray:
        """Commands (n, 4) from the measured bearings, ranges and yaws, and the reference."""
        seen = np.asarray(measurement["visible"], dtype=bool)
        ranges = np.asarray(measurement["ranges"], dtype=float) * seen
        beta = np.asarray(measurement["bearings"], dtype=float)
        beta_d = np.where(seen[:, None], reference.bearings, 0.0)  # unseen: no term
        u = self.law.compute(beta, beta_d, measurement["yaw"],
                             ranges if self.gains.use_ranges else None)
        u += kernel_velocities(measurement["quad_pos"], reference.center, reference.velocity,
                               reference.yaw_rate, reference.scale_rate)
        speed = np.linalg.norm(u[:, :3], axis=1, keepdims=True)
        u[:, :3] *= np.minimum(1.0, self.model.max_speed / np.maximum(speed, 1e-12))
        u[:, 3] = np.clip(u[:, 3], -self.model.max_yaw_rate, self.model.max_yaw_rate)
        return u
