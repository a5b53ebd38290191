"""A cable team of any size: n quadrotors, one cable each, a point mass or a plate.

``multilift/CableTeam-v1`` (system ``cableteam``) is described by a short team spec,
:class:`CableTeamSpec` (``configs/cableteam.yaml`` holds its defaults), from which
:func:`team_system_config` generates the full :class:`~multilift.configs.schema.SystemConfig`
that builds the MuJoCo scene and the nominal model: quadrotor i hangs cable i, the team is
symmetric about the vertical through the load (azimuths 360 i / n deg), and at home every
cable leaves its anchor at ``cable_angle_deg`` from the vertical, outwards.

- ``point_mass``: the cables meet at the load's centre (the ACTS paper's point-mass load
  with n cables); home ``kind: acts`` with (phi_i, theta_i) = (360 i / n, cable_angle_deg).
- ``rigid_body``: a flat disc of radius ``plate_radius`` with one anchor per quadrotor on
  its top face at that radius (azimuth 360 i / n), so the plate's centre of mass hangs
  below the anchors (a pendulum: a team of two still holds it level); inertia of a thin
  disc, m r^2 / 4 about x and y and m r^2 / 2 about z; home ``kind: positions``.

A leaf like :mod:`multilift.configs.schema`: it imports nothing else of multilift.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, ValidationError

from multilift.configs.files import (
    deep_merge,
    packaged_config,
    read_yaml,
    validation_error_to_value_error,
)
from multilift.configs.schema import (
    CABLE_LENGTH_RANGE_M,
    LOAD_MASS_MAX_KG,
    PhysicsConfig,
    QuadrotorConfig,
    StrictModel,
    SystemConfig,
)

Vec3 = tuple[float, float, float]
#: Team sizes of ``multilift/CableTeam-v1``.
TEAM_SIZE_RANGE = (2, 8)
#: Load kinds of ``multilift/CableTeam-v1``.
LOAD_KINDS = ("point_mass", "rigid_body")


class CableTeamSpec(StrictModel):
    """The team of ``multilift/CableTeam-v1``.

    Attributes:
        n_quadrotors: Team size n, 2 to 8.
        load: ``point_mass`` or ``rigid_body`` (a plate with one anchor per quadrotor).
        cable_angle_deg: Angle of every cable from the vertical at home (deg), in (0, 80].
        cable_length: Length of every cable (m).
        load_mass: Load mass (kg).
        load_radius: Radius of the point mass's sphere (m).
        plate_radius: Radius of the plate and of its anchor circle (m), ``rigid_body``.
        plate_thickness: Half-thickness of the plate (m), ``rigid_body``.
        load_position: Load position at home (m).
        quadrotor: The quadrotor, shared by the team.
        physics: Physics settings.
    """

    n_quadrotors: int = Field(4, ge=TEAM_SIZE_RANGE[0], le=TEAM_SIZE_RANGE[1])
    load: Literal["point_mass", "rigid_body"] = "point_mass"
    cable_angle_deg: float = Field(45.0, gt=0.0, le=80.0)
    cable_length: float = Field(1.0, ge=CABLE_LENGTH_RANGE_M[0], le=CABLE_LENGTH_RANGE_M[1])
    load_mass: float = Field(0.65, ge=0.001, le=LOAD_MASS_MAX_KG)
    load_radius: float = Field(0.05, gt=0)
    plate_radius: float = Field(0.3, gt=0)
    plate_thickness: float = Field(0.01, gt=0)
    load_position: Vec3 = (0.0, 0.0, 1.0)
    quadrotor: QuadrotorConfig = QuadrotorConfig()
    physics: PhysicsConfig = PhysicsConfig()


def team_system_config(spec: CableTeamSpec) -> SystemConfig:
    """The system config of a team spec (validated: a home that touches raises).

    Raises:
        ValueError: naming the field, e.g. when the quadrotors would touch at home
            (a large team on short cables at a small ``cable_angle_deg``).
    """
    n, length = spec.n_quadrotors, spec.cable_length
    theta = math.radians(spec.cable_angle_deg)
    azimuths = [360.0 * i / n for i in range(n)]
    plate = spec.load == "rigid_body"
    anchors = [(spec.plate_radius * math.cos(math.radians(a)),
                spec.plate_radius * math.sin(math.radians(a)), spec.plate_thickness)
               if plate else (0.0, 0.0, 0.0) for a in azimuths]
    if plate:
        r2 = spec.plate_radius**2
        load = {"type": "rigid_body", "mass": spec.load_mass, "radius": spec.plate_radius,
                "thickness": spec.plate_thickness,
                "inertia": (spec.load_mass * r2 / 4.0, spec.load_mass * r2 / 4.0,
                            spec.load_mass * r2 / 2.0)}
        x0 = spec.load_position
        home: dict[str, Any] = {"kind": "positions", "load_position": x0, "quad_positions": [
            tuple(x0[c] + b[c] + length * u[c] for c in range(3))
            for b, u in zip(anchors, (_direction(a, theta) for a in azimuths), strict=True)]}
    else:
        load = {"type": "point_mass", "mass": spec.load_mass, "radius": spec.load_radius}
        home = {"kind": "acts", "load_position": spec.load_position,
                "cable_angles_deg": [(a, spec.cable_angle_deg) for a in azimuths]}
    data = {"name": "cableteam", "n_quadrotors": n, "quadrotor": spec.quadrotor.model_dump(),
            "load": load, "physics": spec.physics.model_dump(), "home": home,
            "cables": [{"quadrotor": i, "anchor": anchors[i], "length": length}
                       for i in range(n)]}
    try:
        return SystemConfig.model_validate(data)
    except ValidationError as err:
        raise validation_error_to_value_error(err, "cable team") from None


def _direction(azimuth_deg: float, theta: float) -> Vec3:
    """Unit vector at ``azimuth_deg`` (deg) and ``theta`` (rad) from the vertical."""
    phi = math.radians(azimuth_deg)
    return (math.cos(phi) * math.sin(theta), math.sin(phi) * math.sin(theta), math.cos(theta))


def load_team_spec(config: str | Path | Mapping[str, Any] | CableTeamSpec | None = None,
                   **overrides: Any) -> CableTeamSpec:
    """A validated :class:`CableTeamSpec`: ``configs/cableteam.yaml`` with ``config`` over it.

    Args:
        config: A YAML path (the whole spec), a dict merged over the shipped defaults, a
            ready spec, or ``None`` for the defaults.
        **overrides: Fields set last (``n_quadrotors=6``); ``None`` values are skipped.

    Raises:
        ValueError: naming the field, for unknown keys or values out of range.
    """
    if isinstance(config, CableTeamSpec):
        data = config.model_dump()
    elif isinstance(config, (str, Path)):
        data = read_yaml(config)
    elif isinstance(config, Mapping):
        data = deep_merge(packaged_config("cableteam"), config)
    elif config is None:
        data = packaged_config("cableteam")
    else:
        raise TypeError(f"config must be a path, a dict or a CableTeamSpec, got {config!r}")
    data = deep_merge(data, {k: v for k, v in overrides.items() if v is not None})
    try:
        return CableTeamSpec.model_validate(data)
    except ValidationError as err:
        raise validation_error_to_value_error(err, "cable team config") from None
