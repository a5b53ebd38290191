"""Typed, validated configuration of a cable system (one config builds sim and model).

A system config is a YAML file under ``configs/`` (shipped as package data). It says how
many quadrotors there are, what each one is, what the load is, which cable hangs from
which quadrotor and where it is attached on the load, and a ``home`` configuration the
team starts from. The MuJoCo scene (:mod:`multilift.envs.sim.builder`) and the nominal
analytic model (:mod:`multilift.envs.models.cable_system`) are both built from it, so no
parameter is written twice.

Units are SI; angles are in degrees only where a field name says ``_deg``.
Unknown keys raise ``ValueError`` naming the key (pydantic ``extra="forbid"``).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, ValidationError, model_validator

from multilift.configs.files import (
    deep_merge,
    packaged_config,
    read_yaml,
    validation_error_to_value_error,
)
from multilift.configs.strict_model import StrictModel

Vec3 = tuple[float, float, float]
#: Plausible cable lengths (m) and masses (kg): outside them a config is a typo.
CABLE_LENGTH_RANGE_M = (0.05, 20.0)
QUADROTOR_MASS_MAX_KG = 100.0
LOAD_MASS_MAX_KG = 1000.0


class PhysicsConfig(StrictModel):
    """Physics settings shared by every system.

    Attributes:
        rate_hz: Physics rate (1/timestep); the onboard attitude loops run at it.
            600 Hz divides the papers' control rates 200, 150, 100, 50 and 30 Hz.
        gravity: Magnitude of gravity (m/s^2), acting along -z.
        cable_timeconst: Time constant (s) of the cable-limit constraint (MuJoCo solref).
            Smaller is stiffer; it must stay above two physics timesteps.
        cable_dampratio: Damping ratio of the cable-limit constraint.
    """

    rate_hz: float = Field(600.0, gt=0, le=10_000)
    gravity: float = Field(9.81, gt=0)
    cable_timeconst: float = Field(0.005, gt=0)
    cable_dampratio: float = Field(1.0, gt=0)

    @model_validator(mode="after")
    def _stiffness_resolvable(self) -> PhysicsConfig:
        if self.cable_timeconst < 2.0 / self.rate_hz:
            raise ValueError(
                f"physics.cable_timeconst={self.cable_timeconst} must be >= 2 timesteps "
                f"(2/rate_hz = {2.0 / self.rate_hz:.5f} s)"
            )
        return self


class QuadrotorConfig(StrictModel):
    """One quadrotor: rigid body, four rotors in X layout, onboard attitude loop.

    Attributes:
        mass: Mass (kg).
        inertia: Principal moments of inertia (kg m^2) about body x, y, z.
        arm_length: Distance from the centre of mass to each rotor (m).
        max_thrust: Maximum total thrust f_bar (N); each rotor gives at most a quarter.
        min_thrust: Minimum total thrust (N), >= 0.
        drag_coefficient: Rotor drag torque per unit thrust (m).
        motor_time_constant: First-order rotor lag (s); 0 for none.
        attitude_frequency: Natural frequency of the onboard attitude loop (rad/s).
        attitude_damping: Damping ratio of the onboard attitude loop.
        max_tilt_deg: Largest tilt of the thrust vector the onboard loop accepts (deg).
        radius: Collision radius of the airframe (m).
        velocity_gain: k_R of the ``velocity`` action level, u = k_R (v* - v) (1/s).
        max_acceleration: Bound of the ``acceleration`` and scale of normalised
            acceleration actions (m/s^2).
        max_velocity: Scale of normalised ``velocity`` actions (m/s).
        observer_gain: Gain (1/s) of the onboard momentum observer that estimates the
            external force (cable pull, wind) for the ``acceleration`` and ``velocity``
            levels; 0 disables it.
    """

    mass: float = Field(1.05, ge=0.01, le=QUADROTOR_MASS_MAX_KG)
    inertia: Vec3 = (0.010, 0.010, 0.018)
    arm_length: float = Field(0.2, gt=0)
    max_thrust: float = Field(18.0, gt=0)
    min_thrust: float = Field(0.0, ge=0)
    drag_coefficient: float = Field(0.0135, ge=0)
    motor_time_constant: float = Field(0.0, ge=0)
    attitude_frequency: float = Field(20.0, gt=0)
    attitude_damping: float = Field(0.9, gt=0)
    max_tilt_deg: float = Field(60.0, gt=0, lt=90)
    radius: float = Field(0.25, gt=0)
    velocity_gain: float = Field(15.0, gt=0)
    max_acceleration: float = Field(10.0, gt=0)
    max_velocity: float = Field(2.0, gt=0)
    observer_gain: float = Field(10.0, ge=0)

    @model_validator(mode="after")
    def _thrust_range(self) -> QuadrotorConfig:
        if self.min_thrust >= self.max_thrust:
            raise ValueError(
                f"quadrotor.min_thrust={self.min_thrust} must be < max_thrust={self.max_thrust}"
            )
        if any(i <= 0 for i in self.inertia):
            raise ValueError(f"quadrotor.inertia={self.inertia} must be positive")
        return self


class LoadConfig(StrictModel):
    """The carried load.

    Attributes:
        type: ``point_mass`` (translation only matters, cables meet at the centre) or
            ``rigid_body`` (6-DoF, cables on anchors).
        mass: Mass (kg).
        inertia: Principal moments (kg m^2), used for ``rigid_body``.
        radius: Visual and collision radius of the load (m): a sphere for point masses,
            the half-extent of a flat box for rigid bodies.
        thickness: Half-thickness (m) of a rigid load's box.
    """

    type: Literal["point_mass", "rigid_body"] = "point_mass"
    mass: float = Field(0.65, ge=0.001, le=LOAD_MASS_MAX_KG)
    inertia: Vec3 = (0.01, 0.01, 0.02)
    radius: float = Field(0.05, gt=0)
    thickness: float = Field(0.01, gt=0)


class CableConfig(StrictModel):
    """One massless cable from a quadrotor's centre of mass to an anchor on the load.

    Attributes:
        quadrotor: Index of the quadrotor it hangs from.
        anchor: Attachment point in the load frame (m); (0, 0, 0) for point masses.
        length: Rest (maximum) length (m); the cable pulls when stretched, never pushes.
    """

    quadrotor: int = Field(ge=0)
    anchor: Vec3 = (0.0, 0.0, 0.0)
    length: float = Field(ge=CABLE_LENGTH_RANGE_M[0], le=CABLE_LENGTH_RANGE_M[1])


class ACTSHome(StrictModel):
    """Home of an ACTS: load position and cable angles (phi_i azimuth, theta_i from vertical)."""

    kind: Literal["acts"] = "acts"
    load_position: Vec3 = (0.0, 0.0, 1.0)
    cable_angles_deg: tuple[tuple[float, float], ...]


class FlyCraneHome(StrictModel):
    """Home of a Fly-Crane: load position, ZYX Euler angles and cable-pair angles alpha."""

    kind: Literal["flycrane"] = "flycrane"
    load_position: Vec3 = (0.0, 0.0, 1.0)
    load_euler_deg: Vec3 = (0.0, 0.0, 0.0)
    alpha_deg: Vec3


class PositionsHome(StrictModel):
    """Home given directly as positions (any team)."""

    kind: Literal["positions"] = "positions"
    load_position: Vec3 = (0.0, 0.0, 1.0)
    load_euler_deg: Vec3 = (0.0, 0.0, 0.0)
    quad_positions: tuple[Vec3, ...]


HomeConfig = Annotated[ACTSHome | FlyCraneHome | PositionsHome, Field(discriminator="kind")]


class WallsConfig(StrictModel):
    """Two walls across the x axis with a gap between them: an obstacle to fly through.

    Static boxes with contact, standing on the floor: their mid-plane is x = ``position``,
    they are ``thickness`` thick along x and ``height`` tall, and with the gap between
    them they span ``span`` along y, centred on the gap's centre y = ``gap_center``. The
    team starts on one side of them (:func:`check_walls_clear_of_home`).

    Attributes:
        position: x of the walls' mid-plane (m).
        thickness: Thickness along x (m).
        height: Height above the floor (m).
        span: Length along y of the two walls and the gap together (m).
        gap_width: Width along y of the gap between the walls (m), less than ``span``.
        gap_center: y of the gap's centre (m).
    """

    position: float = Field(ge=-100.0, le=100.0)
    thickness: float = Field(0.1, gt=0, le=10.0)
    height: float = Field(3.0, gt=0, le=100.0)
    span: float = Field(6.0, gt=0, le=200.0)
    gap_width: float = Field(gt=0)
    gap_center: float = Field(0.0, ge=-100.0, le=100.0)

    @model_validator(mode="after")
    def _gap_within_span(self) -> WallsConfig:
        if self.gap_width >= self.span:
            raise ValueError(f"walls.gap_width={self.gap_width} m must be < walls.span="
                             f"{self.span} m (the walls beside the gap would have no length)")
        return self


class SystemConfig(StrictModel):
    """A whole system: n quadrotors, m cables (n <= m <= 2n), one load.

    Attributes:
        name: Short system name (``acts``, ``flycrane``, ``cableteam``).
        n_quadrotors: Team size n.
        quadrotor: The quadrotor description, shared by every member of the team.
        load: The load.
        cables: The m cables.
        home: The configuration episodes start from and hover targets default to.
        physics: Physics settings.
        walls: Two walls with a gap to fly through (``None``: no obstacle).
    """

    name: str
    n_quadrotors: int = Field(ge=1, le=64)
    quadrotor: QuadrotorConfig = QuadrotorConfig()
    load: LoadConfig = LoadConfig()
    cables: tuple[CableConfig, ...]
    home: HomeConfig
    physics: PhysicsConfig = PhysicsConfig()
    walls: WallsConfig | None = None

    @model_validator(mode="after")
    def _topology(self) -> SystemConfig:
        n, m = self.n_quadrotors, len(self.cables)
        if not n <= m <= 2 * n:
            raise ValueError(f"cables: count {m} must lie in n..2n = {n}..{2 * n}")
        per_quad = [0] * n
        for j, cable in enumerate(self.cables):
            if cable.quadrotor >= n:
                raise ValueError(
                    f"cables[{j}].quadrotor={cable.quadrotor} must be in 0..{n - 1}"
                )
            per_quad[cable.quadrotor] += 1
        if min(per_quad) < 1 or max(per_quad) > 2:
            raise ValueError(
                f"cables: each quadrotor must hold 1 or 2 cables, got {per_quad}"
            )
        if self.load.type == "point_mass" and any(any(c.anchor) for c in self.cables):
            raise ValueError("cables[].anchor must be (0, 0, 0) for a point-mass load")
        home = self.home
        if isinstance(home, ACTSHome) and len(home.cable_angles_deg) != m:
            raise ValueError(f"home.cable_angles_deg needs {m} (phi, theta) pairs")
        if isinstance(home, PositionsHome) and len(home.quad_positions) != n:
            raise ValueError(f"home.quad_positions needs {n} positions")
        check_start_geometry(self)
        check_walls_clear_of_home(self)
        return self

    @property
    def m_cables(self) -> int:
        """Number of cables m."""
        return len(self.cables)

    @property
    def load_dof(self) -> int:
        """Wrench dimension d: 3 for a point mass, 6 for a rigid body."""
        return 3 if self.load.type == "point_mass" else 6


def _rotation_zyx(euler_deg: Vec3) -> np.ndarray:
    """R = Rz(psi) Ry(theta) Rx(phi) of ZYX Euler angles [phi, theta, psi] in degrees."""
    phi, theta, psi = np.deg2rad(euler_deg)
    cx, sx, cy, sy, cz, sz = (np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta),
                              np.cos(psi), np.sin(psi))
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    return rz @ ry @ rx


def home_positions(cfg: SystemConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Quadrotor positions (n, 3), load position (3,) and rotation (3, 3) of ``cfg.home``.

    ACTS homes put quadrotor ``cables[j].quadrotor`` at x_p + l_j (sin theta cos phi,
    sin theta sin phi, cos theta); Fly-Crane homes put quadrotor k at the apex of the
    triangle of its two anchors and cables, tilted by alpha_k from the load plane (the
    conventions of the system models). ``None`` for a home that does not fit the team
    (the system's model reports that).

    Raises:
        ValueError: when a Fly-Crane cable pair cannot reach across its anchors.
    """
    home, n = cfg.home, cfg.n_quadrotors
    load_pos = np.asarray(home.load_position, dtype=float)
    if isinstance(home, ACTSHome):
        quads: list[np.ndarray | None] = [None] * n
        for cable, (phi, theta) in zip(cfg.cables, np.deg2rad(home.cable_angles_deg),
                                       strict=True):
            u = np.array([np.cos(phi) * np.sin(theta), np.sin(phi) * np.sin(theta),
                          np.cos(theta)])
            if quads[cable.quadrotor] is None:
                quads[cable.quadrotor] = load_pos + cable.length * u
        return np.array(quads), load_pos, np.eye(3)
    rot = _rotation_zyx(home.load_euler_deg)
    if isinstance(home, PositionsHome):
        return np.asarray(home.quad_positions, dtype=float), load_pos, rot
    pairs = [[j for j, c in enumerate(cfg.cables) if c.quadrotor == k] for k in range(n)]
    if n != 3 or any(len(p) != 2 for p in pairs) or cfg.load.type != "rigid_body":
        return None
    points = []
    for k, ((i, j), alpha) in enumerate(zip(pairs, np.deg2rad(home.alpha_deg), strict=True)):
        b_i, b_j = (np.asarray(cfg.cables[c].anchor, dtype=float) for c in (i, j))
        l_i, l_j = cfg.cables[i].length, cfg.cables[j].length
        base = float(np.linalg.norm(b_j - b_i))
        if not abs(l_i - l_j) < base < l_i + l_j:
            raise ValueError(
                f"cables[{i}], cables[{j}] (quadrotor {k}): anchors {base:.4g} m apart and "
                f"lengths {l_i:.4g} m, {l_j:.4g} m cannot meet at a quadrotor (need "
                "|l_i - l_j| < anchor distance < l_i + l_j)")
        e = (b_j - b_i) / base
        beta = math.acos((l_i**2 + base**2 - l_j**2) / (2.0 * l_i * base))
        normal = np.cross([0.0, 0.0, 1.0], e)
        foot, height = b_i + l_i * math.cos(beta) * e, l_i * math.sin(beta)
        points.append(foot + height * (math.cos(alpha) * normal
                                       + math.sin(alpha) * np.array([0.0, 0.0, 1.0])))
    return load_pos + np.array(points) @ rot.T, load_pos, rot


#: Ground clearance (m) a home must keep below the quadrotors and the load: episodes start
#: perturbed around home (by default +-2 cm on the load and +-2 deg on the cable angles),
#: and a start on the ground ends every episode at its first step.
START_CLEARANCE_M = 0.05


def check_start_geometry(cfg: SystemConfig) -> None:
    """Refuse a home that starts in contact or that the cables cannot hold.

    At home: every quadrotor clears the ground (z > quadrotor.radius +
    :data:`START_CLEARANCE_M`) and every other
    quadrotor (centres >= 2 quadrotor.radius apart), the load clears the ground by
    :data:`START_CLEARANCE_M`, every
    cable spans the distance from its quadrotor to its anchor (distance <= length), and no
    two cables leave one anchor point in the same direction (their quadrotors would sit
    on one line and the cables could not share the load).

    Raises:
        ValueError: naming the quadrotors, cables or load, the distances and the limit.
    """
    placed = home_positions(cfg)
    if placed is None:
        return
    quads, load_pos, rot = placed
    radius = cfg.quadrotor.radius
    if not np.all(np.isfinite(quads)):
        raise ValueError("home: the quadrotor positions are not finite")
    anchors = load_pos + np.array([c.anchor for c in cfg.cables], dtype=float) @ rot.T
    vectors = quads[[c.quadrotor for c in cfg.cables]] - anchors
    spans = np.linalg.norm(vectors, axis=1)
    for i, j in itertools.combinations(range(len(cfg.cables)), 2):
        if (cfg.cables[i].quadrotor == cfg.cables[j].quadrotor
                or np.linalg.norm(anchors[i] - anchors[j]) > 1e-9
                or min(spans[i], spans[j]) < 1e-12):
            continue
        cos = float(vectors[i] @ vectors[j] / (spans[i] * spans[j]))
        if cos > math.cos(math.radians(0.5)):
            raise ValueError(
                f"home: cables[{i}] and cables[{j}] leave the same anchor in the same "
                f"direction ({math.degrees(math.acos(min(cos, 1.0))):.3g} deg apart; "
                "coincident attachment directions): give them distinct angles")
    for j, (cable, span) in enumerate(zip(cfg.cables, spans, strict=True)):
        if span > cable.length * (1.0 + 1e-6) + 1e-9:
            raise ValueError(
                f"home: cables[{j}] (length {cable.length:.4g} m) cannot span the "
                f"{span:.4g} m from quadrotor {cable.quadrotor} to its anchor")
    for i, pos in enumerate(quads):
        if pos[2] <= radius + START_CLEARANCE_M:
            raise ValueError(
                f"home: quadrotor {i} is at z = {pos[2]:.4g} m, below the ground clearance "
                f"(it must be above quadrotor.radius + {START_CLEARANCE_M} m = "
                f"{radius + START_CLEARANCE_M:.4g} m)")
    for i, j in itertools.combinations(range(len(quads)), 2):
        dist = float(np.linalg.norm(quads[i] - quads[j]))
        if dist < 2.0 * radius:
            raise ValueError(
                f"home: quadrotors {i} and {j} are {dist:.4g} m apart, less than "
                f"2 x quadrotor.radius = {2.0 * radius:.4g} m: they touch at the start "
                "(cables too short, or cable angles too close)")
    load = cfg.load
    half = ([load.radius] * 3 if load.type == "point_mass"
            else [load.radius, load.radius, load.thickness])
    lowest = load_pos[2] - float(np.abs(rot[2]) @ np.asarray(half))
    if lowest <= START_CLEARANCE_M:
        raise ValueError(f"home: the load reaches z = {lowest:.4g} m, within "
                         f"{START_CLEARANCE_M} m of the ground, where the start perturbation "
                         "touches it (raise home.load_position)")


def check_walls_clear_of_home(cfg: SystemConfig) -> None:
    """Refuse walls that the team at home touches: it must start on one side of them.

    Every quadrotor's hull (``quadrotor.radius``) and the load's hull must stay off the
    slab |x - walls.position| <= walls.thickness / 2 (so do the cables between them).

    Raises:
        ValueError: naming the body, its distance to the walls' mid-plane and the limit.
    """
    walls, placed = cfg.walls, home_positions(cfg)
    if walls is None or placed is None:
        return
    quads, load_pos, rot = placed
    load = cfg.load
    half = ([load.radius] * 3 if load.type == "point_mass"
            else [load.radius, load.radius, load.thickness])
    bodies = [(f"quadrotor {i}", pos[0], cfg.quadrotor.radius) for i, pos in enumerate(quads)]
    bodies.append(("the load", load_pos[0], float(np.abs(rot[0]) @ np.asarray(half))))
    for name, x, reach in bodies:
        limit = walls.thickness / 2.0 + reach
        if abs(x - walls.position) <= limit:
            raise ValueError(
                f"walls.position={walls.position} m: {name} starts at x = {x:.4g} m, within "
                f"{limit:.4g} m of the walls' mid-plane (half their thickness plus its "
                "radius): the team must start on one side of the walls")
    sides = {np.sign(x - walls.position) for _, x, _ in bodies}
    if len(sides) > 1:
        raise ValueError(f"walls.position={walls.position} m lies between the team's bodies "
                         "at home: the team must start on one side of the walls")


def load_system_config(
    default: str,
    config: str | Path | Mapping[str, Any] | SystemConfig | None = None,
    **overrides: Any,
) -> SystemConfig:
    """Build a validated :class:`SystemConfig`.

    Args:
        default: Name of the shipped config the others start from (``acts``).
        config: A path to a YAML file, a dict merged over the default, or a ready
            :class:`SystemConfig`; ``None`` for the default alone.
        **overrides: Nested dict fragments merged last (e.g. ``load={"mass": 1.2}``).

    Raises:
        ValueError: on unknown keys or out-of-range values, naming the field.
    """
    if isinstance(config, SystemConfig):
        data = config.model_dump()
    else:
        data = packaged_config(default)
        if isinstance(config, (str, Path)):
            data = read_yaml(config)
        elif isinstance(config, Mapping):
            data = deep_merge(data, config)
        elif config is not None:
            raise TypeError(f"config must be a path, a dict or a SystemConfig, got {config!r}")
    for key, value in overrides.items():
        data = deep_merge(data, {key: value})
    try:
        return SystemConfig.model_validate(data)
    except ValidationError as err:
        raise validation_error_to_value_error(err, "system config") from None


def with_cable_length(cfg: SystemConfig, length: float) -> SystemConfig:
    """Return ``cfg`` with every cable set to ``length`` (m), validated."""
    data = cfg.model_dump()
    for cable in data["cables"]:
        cable["length"] = length
    try:
        return SystemConfig.model_validate(data)
    except ValidationError as err:
        raise validation_error_to_value_error(err, "cable_length") from None
