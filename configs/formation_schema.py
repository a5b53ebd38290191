"""Typed configuration of a bearing formation of quadrotors (paper, formation part).

n quadrotors (3 to 16), no load and no links: a directed sensing graph says which agent
measures which (edge (i, j): agent i sees agent j, its camera gives the bearing
beta_ij = R_i^T p_ij / d_ij in its own frame). The config says how many agents there are,
the quadrotor (the cable systems' :class:`QuadrotorConfig`), the graph, the desired
formation (whose bearings are the goal), the sensing (noise, camera field of view),
obstacles, the task (start, convergence threshold, manoeuvre) and the control rate. The
MuJoCo scene and the controllers' nominal model are both built from it.

A scenario (``configs/scenarios/formation.yaml``) is a fragment merged over the shipped
``configs/formation.yaml``; env keyword arguments (``config=``) are merged last.

Units are SI; angles are in degrees only where a field name says ``_deg``. This module is
a leaf: it imports nothing of the package but :mod:`multilift.configs.schema`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import Field, ValidationError, model_validator

from multilift.configs.files import (
    deep_merge,
    packaged_config,
    read_yaml,
    validation_error_to_value_error,
)
from multilift.configs.schema import PhysicsConfig, QuadrotorConfig
from multilift.configs.strict_model import StrictModel

_DEFAULT_SIZE_M = 3.0  # m: the generic formation's cube side for 4 agents

Vec3 = tuple[float, float, float]
#: Team sizes a formation config accepts.
N_AGENTS_RANGE = (3, 16)


class GraphConfig(StrictModel):
    """The directed sensing graph.

    Attributes:
        kind: ``complete`` (every ordered pair), ``previous_two`` (agent i sees i-1 and
            i-2; minimally rigid), ``cyclic`` (agent i sees the next ``neighbours``, mod n),
            ``nearest`` (agent i sees its ``neighbours`` nearest in the desired formation)
            or ``edges`` (the list ``edges``).
        neighbours: Out-degree of ``cyclic`` and ``nearest``; ``None``: min(3, n - 1)
            (:meth:`FormationConfig.graph_neighbours`).
        edges: Pairs (i, j) of ``kind: edges``.
    """

    kind: Literal["complete", "previous_two", "cyclic", "nearest", "edges"] = "cyclic"
    neighbours: int | None = Field(None, ge=1, le=15)
    edges: tuple[tuple[int, int], ...] = ()

    @model_validator(mode="after")
    def _edges_for_kind(self) -> GraphConfig:
        if (self.kind == "edges") != bool(self.edges):
            raise ValueError("graph.edges is given exactly when graph.kind is 'edges'")
        return self


class DesiredFormationConfig(StrictModel):
    """The formation whose bearings are the goal.

    Attributes:
        positions: Agent positions (n, 3), m; ``None`` draws a generic formation.
        yaws_deg: Agent yaws (n,), deg; ``None`` with ``face_neighbours`` false gives 0.
        seed: Seed of the generic formation drawn when ``positions`` is ``None``.
        size_m: Side of the cube the generic formation is drawn in, m; ``None``: 3 m for
            4 agents, growing as sqrt(n / 4) (:meth:`FormationConfig.desired_size_m`).
        min_separation_m: Smallest distance between two agents of the drawn formation, m.
        center: Centre of the formation (the drawn one, and the start's), m.
        face_neighbours: Turn each agent's camera (body x) to the mean direction of the
            agents it sees (a formation whose bearings fit a camera's field of view).
        assignment: ``fixed``: agent i takes place i of the shape; ``free``: the places
            are assigned at each reset from the start (the Hungarian method on the
            distances to the shape placed on the start, :mod:`multilift.envs.models.
            formation_assignment`), so that a local controller need not make agents pass.
    """

    positions: tuple[Vec3, ...] | None = None
    yaws_deg: tuple[float, ...] | None = None
    seed: int = Field(0, ge=0)
    size_m: float | None = Field(None, gt=0, le=100)
    min_separation_m: float = Field(1.0, gt=0)
    center: Vec3 = (0.0, 0.0, 2.5)
    face_neighbours: bool = False
    assignment: Literal["fixed", "free"] = "fixed"


class SensingConfig(StrictModel):
    """Each agent's sensing: bearings (camera), ranges, its own state.

    Attributes:
        bearing_noise_deg: Standard deviation of the bearing direction noise, deg (a
            rotation about a random axis normal to the bearing).
        range_noise_m: Standard deviation of the range noise, m.
        fov_half_angle_deg: Half angle of the camera's cone about body x, deg; ``None`` for
            an omnidirectional sensor. A bearing outside the cone is not seen.
    """

    bearing_noise_deg: float = Field(0.0, ge=0, le=10)
    range_noise_m: float = Field(0.0, ge=0, le=1)
    fov_half_angle_deg: float | None = Field(None, gt=0, le=180)


class ObstacleConfig(StrictModel):
    """A vertical cylinder standing on the floor.

    Attributes:
        center: Axis position (x, y), m.
        radius: Radius, m.
        height: Height, m.
    """

    center: tuple[float, float]
    radius: float = Field(gt=0, le=20)
    height: float = Field(6.0, gt=0)


class ManoeuvreConfig(StrictModel):
    """Steering of the formation along the kernel of the bearing kinematics (paper, eq. 3).

    Attributes:
        start_time_s: When the manoeuvre starts, s (the formation has converged before).
        velocity: Translation velocity v_F, m/s (world frame).
        yaw_rate_deg_s: Rotation rate of the formation about z, deg/s.
        scale_rate: Relative scale rate s_dot / s, 1/s.
    """

    start_time_s: float = Field(10.0, ge=0)
    velocity: Vec3 = (0.0, 0.0, 0.0)
    yaw_rate_deg_s: float = Field(0.0, ge=-90, le=90)
    scale_rate: float = Field(0.0, ge=-0.2, le=0.2)


class MorphConfig(StrictModel):
    """The desired shape changing with time, from ``desired.positions`` to ``positions``.

    The desired positions are P(t) = P_0 + a(t) (P_1 - P_0) with the smoothstep
    a = 3 x^2 - 2 x^3 of x = (t - start_time_s) / duration_s clipped to [0, 1]; the
    desired bearings follow (a shape may pass near, or through, a configuration where the
    graph loses bearing rigidity: only both ends are checked rigid).

    Attributes:
        positions: The shape P_1 at the end (n, 3), m.
        start_time_s: When the morph starts, s.
        duration_s: How long it takes, s.
    """

    positions: tuple[Vec3, ...]
    start_time_s: float = Field(5.0, ge=0)
    duration_s: float = Field(10.0, gt=0)


class FormationTaskConfig(StrictModel):
    """What an episode asks for.

    Attributes:
        duration_s: Episode length, s.
        start: ``perturbed`` (the desired formation, each agent moved by up to
            ``start_spread_m`` per axis and turned by up to ``start_yaw_spread_deg``) or
            ``random`` (agents anywhere in a cube of side ``start_spread_m`` about the
            centre, yaws up to ``start_yaw_spread_deg``).
        start_spread_m: See ``start``, m; ``None``: the desired formation's cube side
            for ``random``, 1 m for ``perturbed`` (:meth:`FormationConfig.start_spread_m`).
        start_yaw_spread_deg: See ``start``, deg.
        start_min_separation_m: Smallest distance between two starting agents, m.
        converged_bearing_error: Threshold of the RMS bearing error per edge
            sqrt(mean_ij |beta_ij - beta*_ij|^2) (dimensionless, about the angle in rad)
            under which the formation counts as converged.
        max_distance_m: An agent farther than this from the formation's reference centre
            ends the episode (``tracking_error``), m.
        manoeuvre: The steering command after convergence; ``None`` for none.
        morph: The desired shape's change with time; ``None``: it is fixed.
    """

    duration_s: float = Field(30.0, gt=0)
    start: Literal["perturbed", "random"] = "perturbed"
    start_spread_m: float | None = Field(None, ge=0)
    start_yaw_spread_deg: float = Field(45.0, ge=0, le=180)
    start_min_separation_m: float = Field(0.8, gt=0)
    converged_bearing_error: float = Field(0.05, gt=0, le=1)
    max_distance_m: float = Field(20.0, gt=0)
    manoeuvre: ManoeuvreConfig | None = None
    morph: MorphConfig | None = None


class FormationConfig(StrictModel):
    """A bearing formation: team, graph, goal, sensing, obstacles, task.

    Attributes:
        name: Config name.
        description: One line for ``multilift list``.
        n_agents: Number of quadrotors n.
        control_rate_hz: Rate of the formation controller (Hz); must divide the physics rate.
        max_yaw_rate_deg_s: Scale of normalised yaw-rate actions, deg/s.
        safety_distance_m: Centre distance two agents (or an agent and an obstacle's
            surface) should keep, m; the MPC's collision constraint and the
            ``min_distance_m`` verdict use it.
        min_altitude_m: Lowest altitude the MPC plans for (the floor as a constraint), m.
        physics: Physics rate and gravity (the cable fields are unused).
        quadrotor: The quadrotor (limits, velocity gain k_R of the ``velocity`` level).
        graph: The sensing graph.
        desired: The desired formation.
        sensing: Bearings, ranges, camera field of view.
        obstacles: Obstacles (vertical cylinders).
        task: Start, convergence, manoeuvre.
        controller_gains: Per-controller gain overrides for this config or scenario.
    """

    name: str = "formation"
    description: str = ""
    n_agents: int = Field(4, ge=N_AGENTS_RANGE[0], le=N_AGENTS_RANGE[1])
    control_rate_hz: float = Field(20.0, gt=0)
    max_yaw_rate_deg_s: float = Field(90.0, gt=0, le=720)
    safety_distance_m: float = Field(0.6, gt=0)
    min_altitude_m: float = Field(0.6, gt=0)
    physics: PhysicsConfig = PhysicsConfig()
    quadrotor: QuadrotorConfig = QuadrotorConfig()
    graph: GraphConfig = GraphConfig()
    desired: DesiredFormationConfig = DesiredFormationConfig()
    sensing: SensingConfig = SensingConfig()
    obstacles: tuple[ObstacleConfig, ...] = ()
    task: FormationTaskConfig = FormationTaskConfig()
    controller_gains: dict[str, dict[str, Any]] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _sizes(self) -> FormationConfig:
        n = self.n_agents
        d = self.desired
        if d.positions is not None and len(d.positions) != n:
            raise ValueError(f"desired.positions has {len(d.positions)} rows for "
                             f"n_agents = {n}")
        if d.yaws_deg is not None and len(d.yaws_deg) != n:
            raise ValueError(f"desired.yaws_deg has {len(d.yaws_deg)} values for "
                             f"n_agents = {n}")
        morph = self.task.morph
        if morph is not None and (d.positions is None or len(morph.positions) != n):
            raise ValueError(f"task.morph.positions needs desired.positions and n_agents = {n} "
                             "rows")
        if morph is not None and d.assignment != "fixed":
            raise ValueError("task.morph needs desired.assignment = 'fixed' (a morph moves "
                             "labelled places)")
        if d.yaws_deg is not None and d.face_neighbours:
            raise ValueError("desired.yaws_deg and desired.face_neighbours exclude each other")
        if (self.graph.kind in ("cyclic", "nearest") and self.graph.neighbours is not None
                and self.graph.neighbours >= n):
            raise ValueError(f"graph.neighbours = {self.graph.neighbours} must be < n_agents "
                             f"= {n}")
        for k, (i, j) in enumerate(self.graph.edges):
            if not (0 <= i < n and 0 <= j < n) or i == j:
                raise ValueError(f"graph.edges[{k}] = ({i}, {j}): indices must be distinct, "
                                 f"in [0, {n})")
        if self.safety_distance_m < 2 * self.quadrotor.radius:
            raise ValueError(f"safety_distance_m = {self.safety_distance_m} must be >= two "
                             f"hull radii (2 x quadrotor.radius = {2 * self.quadrotor.radius})")
        return self

    # The defaults that scale with n_agents are resolved here, at use, so that a config
    # dumped and rebuilt with another n_agents scales again.
    def graph_neighbours(self) -> int:
        """Out-degree of a ``cyclic`` or ``nearest`` graph: the field, else min(3, n - 1)."""
        g = self.graph.neighbours
        return min(3, self.n_agents - 1) if g is None else g

    def desired_size_m(self) -> float:
        """Side of the generic formation's cube, m: ``desired.size_m`` or 3 sqrt(n / 4).

        The square root keeps a whole draw of n agents ``desired.min_separation_m`` apart
        likely (about 3 % of draws at 16 agents 1.2 m apart, 33 % at 4).
        """
        size = self.desired.size_m
        return _DEFAULT_SIZE_M * math.sqrt(self.n_agents / 4) if size is None else size

    def start_spread_m(self) -> float:
        """The start's spread, m: ``task.start_spread_m``, else its default.

        The default is the desired cube side for a ``random`` start, 1 m for a ``perturbed`` one.
        """
        spread = self.task.start_spread_m
        if spread is not None:
            return spread
        return self.desired_size_m() if self.task.start == "random" else 1.0


@cache
def _scenario_table() -> dict[str, dict[str, Any]]:
    ref = resources.files("multilift.configs").joinpath("scenarios/formation.yaml")
    return yaml.safe_load(ref.read_text(encoding="utf-8")) or {}


def formation_scenario_names() -> list[str]:
    """Names (``formation/<key>``) of the shipped formation scenarios."""
    return [f"formation/{k}" for k in _scenario_table()]


def load_formation_config(
    config: str | Path | Mapping[str, Any] | FormationConfig | None = None,
    scenario: str | Mapping[str, Any] | None = None,
) -> FormationConfig:
    """Build a validated :class:`FormationConfig`: shipped default, scenario, then config.

    Args:
        config: A YAML path (replaces the default), a dict merged last, or a ready config.
        scenario: A shipped scenario name (``formation/converge-n4``) or a fragment dict
            (``base: name`` starts it from a shipped one); ``None`` for none.

    Raises:
        ValueError: on unknown names or keys and out-of-range values, naming the field.
    """
    if isinstance(config, FormationConfig):
        if scenario is not None:
            raise ValueError("a ready FormationConfig already holds its scenario: pass "
                             "scenario=None")
        return config
    data = packaged_config("formation")
    if isinstance(config, (str, Path)):
        data = read_yaml(config)
    table = _scenario_table()
    if isinstance(scenario, str):
        system, _, short = scenario.partition("/")
        if system != "formation" or short not in table:
            raise ValueError(f"scenario={scenario!r} is unknown; known for formation: "
                             f"{formation_scenario_names()}")
        data = deep_merge(data, {"name": scenario, **table[short]})
    elif isinstance(scenario, Mapping):
        frag = dict(scenario)
        base = frag.pop("base", None)
        if base is not None:
            short = str(base).partition("/")[2] or str(base)
            if short not in table:
                raise ValueError(f"scenario.base={base!r} is unknown; known: "
                                 f"{formation_scenario_names()}")
            data = deep_merge(data, {"name": f"formation/{short}", **table[short]})
        data = deep_merge(data, {"name": "formation/custom", **frag})
    elif scenario is not None:
        raise TypeError(f"scenario must be a name or a dict, got {scenario!r}")
    if isinstance(config, Mapping):
        data = deep_merge(data, config)
    elif config is not None and not isinstance(config, (str, Path)):
        raise TypeError(f"config must be a path, a dict or a FormationConfig, got {config!r}")
    try:
        return FormationConfig.model_validate(data)
    except ValidationError as err:
        raise validation_error_to_value_error(err, "formation config") from None
