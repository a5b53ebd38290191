"""The nominal model of a bearing formation, built from its config (numpy, no MuJoCo).

:class:`FormationModel` holds what the env and the controllers both believe: the sensing
graph, the desired formation and its bearings (the goal), the camera's field of view, the
obstacles, the safety distance and the quadrotors' command limits. Building it checks
that the graph makes the desired formation infinitesimally bearing rigid
(:func:`~multilift.envs.models.bearing.non_rigidity_reason`) and that every desired
bearing fits the camera's cone, and refuses the config otherwise, saying why, before
anything flies.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from multilift.configs.formation_schema import FormationConfig
from multilift.envs.models import bearing as bm

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def build_graph(cfg: FormationConfig, desired_positions: FloatArray) -> IntArray:
    """The config's sensing edges (m, 2) for the desired formation."""
    g, n = cfg.graph, cfg.n_agents
    if g.kind == "complete":
        return bm.complete_graph(n)
    if g.kind == "previous_two":
        return bm.previous_two_graph(n)
    if g.kind == "cyclic":
        return bm.cyclic_graph(n, cfg.graph_neighbours())
    if g.kind == "nearest":
        return bm.nearest_graph(desired_positions, cfg.graph_neighbours())
    return bm.check_edges(np.array(g.edges, dtype=np.int64), n)


def desired_formation(cfg: FormationConfig) -> tuple[FloatArray, FloatArray]:
    """Desired positions (n, 3), m, about ``desired.center``, and yaws (n,), rad (no graph)."""
    d, n = cfg.desired, cfg.n_agents
    if d.positions is not None:
        pos = np.array(d.positions, dtype=float)
    else:
        rng = np.random.default_rng(d.seed)
        pos, _ = bm.generic_formation(n, rng, cfg.desired_size_m(), d.min_separation_m)
        pos = pos - pos.mean(axis=0) + np.array(d.center)
    yaws = np.deg2rad(np.array(d.yaws_deg, dtype=float)) if d.yaws_deg is not None \
        else np.zeros(n)
    return pos, yaws


@dataclass(frozen=True)
class FormationModel:
    """What the controllers of a formation know (SI units, radians).

    Attributes:
        n: Number of agents.
        edges: Sensing edges (m, 2): (i, j) = agent i measures agent j.
        desired_positions: A formation with the desired bearings (n, 3), m.
        desired_yaws: Its yaws (n,), rad.
        desired_bearings: beta*_ij (m, 3), each in its observer's frame.
        fov_half_angle: Camera half angle about body x, rad (``None``: omnidirectional).
        obstacle_centers: Obstacle axes (k, 2), m.
        obstacle_radii: Obstacle radii (k,), m.
        safety_distance: Distance to keep between agents and from obstacle surfaces, m.
        min_altitude: Lowest altitude to plan for, m.
        max_speed: Largest commanded speed per axis (``quadrotor.max_velocity``), m/s.
        max_yaw_rate: Largest commanded yaw rate, rad/s.
        dt: Control period, s.
    """

    n: int
    edges: IntArray
    desired_positions: FloatArray
    desired_yaws: FloatArray
    desired_bearings: FloatArray
    fov_half_angle: float | None
    obstacle_centers: FloatArray
    obstacle_radii: FloatArray
    safety_distance: float
    min_altitude: float
    max_speed: float
    max_yaw_rate: float
    dt: float

    @classmethod
    def from_config(cls, cfg: FormationConfig) -> FormationModel:
        """Build and check the model of ``cfg``.

        Raises:
            ValueError: if the graph does not make the desired formation bearing rigid
                (the message gives the rank, the kernel and the blind agents), or a desired
                bearing lies outside the camera's field of view.
        """
        pos, yaws = desired_formation(cfg)
        edges = build_graph(cfg, pos)
        if cfg.desired.face_neighbours:
            yaws = bm.facing_yaws(pos, edges)
        reason = bm.non_rigidity_reason(pos, yaws, edges)
        if reason is not None:
            raise ValueError(f"graph {cfg.graph.kind!r} ({len(edges)} edges) on the desired "
                             f"formation of {cfg.n_agents} agents: {reason}; a bearing "
                             "controller cannot reach a unique shape, so the run is refused")
        beta = bm.bearings(pos, yaws, edges)
        fov = cfg.sensing.fov_half_angle_deg
        half = None if fov is None else float(np.deg2rad(fov))
        outside = ~bm.in_field_of_view(beta, half)
        if np.any(outside):
            raise ValueError(f"desired bearings of edges {edges[outside].tolist()} lie outside "
                             f"the camera's {fov} deg half-angle field of view; widen "
                             "sensing.fov_half_angle_deg or set desired.face_neighbours")
        obs = cfg.obstacles
        return cls(
            n=cfg.n_agents, edges=edges, desired_positions=pos, desired_yaws=yaws,
            desired_bearings=beta, fov_half_angle=half,
            obstacle_centers=np.array([o.center for o in obs], dtype=float).reshape(-1, 2),
            obstacle_radii=np.array([o.radius for o in obs], dtype=float),
            safety_distance=cfg.safety_distance_m, min_altitude=cfg.min_altitude_m,
            max_speed=cfg.quadrotor.max_velocity,
            max_yaw_rate=float(np.deg2rad(cfg.max_yaw_rate_deg_s)),
            dt=1.0 / cfg.control_rate_hz,
        )

    def with_desired(self, positions: FloatArray, yaws: FloatArray) -> FormationModel:
        """This model asked for another desired formation (graph, cones, limits kept).

        Args:
            positions: Desired positions (n, 3), m.
            yaws: Desired yaws (n,), rad.

        Returns:
            The model with those positions and yaws and their bearings (not checked: see
            :meth:`desired_problem`).
        """
        return replace(self, desired_positions=positions, desired_yaws=yaws,
                       desired_bearings=bm.bearings(positions, yaws, self.edges))

    def desired_problem(self) -> str | None:
        """Why the desired formation cannot be a goal, or None.

        Not infinitesimally bearing rigid under the graph, or a desired bearing outside
        its observer's camera cone.
        """
        reason = bm.non_rigidity_reason(self.desired_positions, self.desired_yaws,
                                        self.edges)
        if reason is not None:
            return reason
        outside = ~bm.in_field_of_view(self.desired_bearings, self.fov_half_angle)
        if np.any(outside):
            return f"desired bearings of edges {self.edges[outside].tolist()} lie outside the cone"
        return None

    @property
    def m(self) -> int:
        """Number of edges."""
        return int(self.edges.shape[0])

    def out_edges(self, agent: int) -> IntArray:
        """Indices (into ``edges``) of the bearings agent ``agent`` measures."""
        return np.flatnonzero(self.edges[:, 0] == agent)

    @property
    def max_out_degree(self) -> int:
        """The most bearings one agent measures."""
        return int(np.bincount(self.edges[:, 0], minlength=self.n).max())


class FormationReference(NamedTuple):
    """What the formation is asked for at one instant (broadcast to every agent).

    Attributes:
        time: Time, s.
        bearings: Desired bearings beta*_ij (m, 3), each in its observer's frame.
        velocity: Manoeuvre translation v_F (3,), m/s, world frame.
        yaw_rate: Manoeuvre rotation psi_dot_F about z, rad/s.
        scale_rate: Manoeuvre relative scale rate s_dot / s, 1/s.
        center: The team's centre c (3,), m, about which it rotates and scales.
    """

    time: float
    bearings: FloatArray
    velocity: FloatArray
    yaw_rate: float
    scale_rate: float
    center: FloatArray


def kernel_projection_error(positions: FloatArray, velocities: FloatArray,
                            yaw_rates: FloatArray, reference: FormationReference) -> float:
    """RMS per agent of (the team's motion along the kernel of B) - (the manoeuvre).

    The kernel part of q_dot is its projection on the five trivial motions (translations,
    collective yaw, scaling about the centroid); the manoeuvre is
    :func:`~multilift.envs.models.bearing.kernel_velocities`. Motion that changes the
    bearings (convergence) is orthogonal to the kernel and does not count.
    """
    t = bm.trivial_motions(positions)
    qdot = np.concatenate([velocities, yaw_rates[:, None]], axis=1).ravel()
    coef, *_ = np.linalg.lstsq(t, qdot, rcond=None)
    want = bm.kernel_velocities(positions, positions.mean(axis=0), reference.velocity,
                                reference.yaw_rate, reference.scale_rate).ravel()
    return float(np.linalg.norm(t @ coef - want) / np.sqrt(positions.shape[0]))
