"""Configuration of the Flying Parallel Robot (FPR) prototype (paper, FPR part).

The paper's prototype (Six et al., 2018) is a moving platform, three rigid legs attached
to it by revolute joints, and a quadrotor on each leg's end by a spherical joint. The
paper gives no dimensions; the defaults below are our documented choice, plausible for a
prototype carried by three 1.05 kg quadrotors (the ACTS quadrotor of ``acts.yaml``):

- platform: a 0.30 kg plate of radius 0.15 m (the attachment circle), inertia of a thin
  disc, m r^2 / 4 = 1.7e-3 kg m^2 about x and y and m r^2 / 2 = 3.4e-3 kg m^2 about z;
- legs: 0.60 m carbon tubes of 0.05 kg, a uniform rod: m l^2 / 12 = 1.5e-3 kg m^2 about
  the two axes across it, and 1e-6 kg m^2 about its own axis (a 1 cm tube);
- hinges at three attachment points 120 deg apart on the platform circle (azimuths 0,
  120, 240 deg), each hinge axis tangent to the circle, so that a leg swings in the
  vertical plane through the platform's centre. The leg angle is the elevation of the
  leg above the platform plane (rad, positive up: the quadrotors fly above the platform);
- joint limits 5 to 85 deg of elevation: at 0 deg a quadrotor's rotors would be level
  with the platform, at 90 deg the three quadrotors would be 0.26 m apart, closer than two
  hull radii (2 x 0.25 m); the home elevation is 45 deg, which puts the quadrotors
  0.99 m apart.

- the quadrotors are the shared quadrotor description (``QuadrotorConfig``: 1.05 kg, 18 N,
  rotors and onboard loops), as in ``acts.yaml``;
- the end effector is a 0.15 m tool under the platform's centre with a 2 cm ball tip;
  the optional contact surface is a horizontal plate (off by default).

This module is a leaf: it imports nothing of the package but
:mod:`multilift.configs.schema` (its strict base, the quadrotor and physics blocks that
every system shares).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import Field, ValidationError, model_validator

from multilift.configs.files import deep_merge, read_yaml, validation_error_to_value_error
from multilift.configs.schema import START_CLEARANCE_M, PhysicsConfig, QuadrotorConfig
from multilift.configs.strict_model import StrictModel

Vec3 = tuple[float, float, float]


def _check_inertia(name: str, inertia: Vec3) -> None:
    """Principal moments must be positive and satisfy the triangle inequality."""
    a, b, c = inertia
    if min(a, b, c) <= 0:
        raise ValueError(f"{name}: principal moments must be positive, got {inertia}")
    if a + b < c or b + c < a or a + c < b:
        raise ValueError(f"{name}: principal moments violate the triangle inequality: {inertia}")


class FprPlatformConfig(StrictModel):
    """The moving platform: a rigid body whose centre of mass is its frame's origin.

    Attributes:
        mass: Mass (kg).
        inertia: Principal moments of inertia (kg m^2) about the platform's x, y, z.
        radius: Radius of the circle of the leg attachment points (m).
    """

    mass: float = Field(0.30, gt=0)
    inertia: Vec3 = (1.7e-3, 1.7e-3, 3.4e-3)
    radius: float = Field(0.15, gt=0)

    @model_validator(mode="after")
    def _inertia(self) -> FprPlatformConfig:
        _check_inertia("platform.inertia", self.inertia)
        return self


class FprLegConfig(StrictModel):
    """One rigid leg: a uniform rod from its hinge (at the platform) to its quadrotor.

    Attributes:
        length: Distance from the hinge axis to the spherical joint (m).
        mass: Mass (kg); the centre of mass is at mid-length.
        inertia: Principal moments about the centre of mass (kg m^2): along the leg, then
            the two axes across it (the hinge axis, and the third).
        angle_min_deg: Lower joint limit, elevation above the platform plane (deg).
        angle_max_deg: Upper joint limit (deg).
        home_angle_deg: Elevation at the home configuration (deg).
    """

    length: float = Field(0.60, gt=0)
    mass: float = Field(0.05, gt=0)
    inertia: Vec3 = (1e-6, 1.5e-3, 1.5e-3)
    angle_min_deg: float = Field(5.0, ge=-180, le=180)
    angle_max_deg: float = Field(85.0, ge=-180, le=180)
    home_angle_deg: float = 45.0

    @model_validator(mode="after")
    def _limits(self) -> FprLegConfig:
        _check_inertia("leg.inertia", self.inertia)
        if not self.angle_min_deg < self.angle_max_deg:
            raise ValueError("leg: angle_min_deg must be below angle_max_deg")
        if not self.angle_min_deg <= self.home_angle_deg <= self.angle_max_deg:
            raise ValueError("leg: home_angle_deg must lie within the joint limits")
        return self


class FprToolConfig(StrictModel):
    """The end effector: a rigid tool under the platform's centre, tipped by a ball.

    Attributes:
        length: Distance from the platform's centre to the tip, along -z of the platform
            (m).
        radius: Radius of the tip's contact sphere (m).
    """

    length: float = Field(0.15, gt=0, le=2.0)
    radius: float = Field(0.02, gt=0, le=0.2)


class FprSurfaceConfig(StrictModel):
    """An optional horizontal plate under the platform to push on (a contact surface).

    Attributes:
        enabled: Whether the scene has the plate.
        height: Height of the plate's top (m, world z).
        center: Centre of the plate in x and y (m, world).
        half_size: Half-extent of the square plate (m).
    """

    enabled: bool = False
    height: float = Field(0.6, gt=0)
    center: tuple[float, float] = (0.0, 0.0)
    half_size: float = Field(0.5, gt=0)


class FprConfig(StrictModel):
    """The FPR prototype: platform, three legs and three quadrotors (paper, FPR part).

    Attributes:
        name: Model name.
        platform: The moving platform.
        leg: The three identical legs.
        quadrotor: The three identical quadrotors: the shared quadrotor description of
            :class:`~multilift.configs.schema.QuadrotorConfig` (rotors, thrust limits,
            onboard loops), whose mass and inertia are those of ``acts.yaml``'s.
        tool: The end effector under the platform.
        surface: The optional contact surface.
        attachment_azimuths_deg: Azimuths of the hinge points on the platform circle (deg,
            about the platform's z from its x); each hinge axis is tangent to the circle.
        home_position: Platform position at the home configuration (m, world).
        physics: Physics rate (Hz) and gravity (m/s^2, along -z of the world).
    """

    name: str = "fpr"
    platform: FprPlatformConfig = FprPlatformConfig()
    leg: FprLegConfig = FprLegConfig()
    quadrotor: QuadrotorConfig = QuadrotorConfig()
    tool: FprToolConfig = FprToolConfig()
    surface: FprSurfaceConfig = FprSurfaceConfig()
    attachment_azimuths_deg: Vec3 = (0.0, 120.0, 240.0)
    home_position: Vec3 = (0.0, 0.0, 1.0)
    physics: PhysicsConfig = PhysicsConfig()

    @property
    def n_quadrotors(self) -> int:
        """Team size: three quadrotors, one per leg."""
        return 3

    @property
    def m_cables(self) -> int:
        """No cables: the legs are rigid."""
        return 0

    @model_validator(mode="after")
    def _clearance(self) -> FprConfig:
        tip = self.home_position[2] - self.tool.length - self.tool.radius
        if tip <= START_CLEARANCE_M:
            raise ValueError(f"home_position: the tool tip reaches z = {tip:.4g} m, within "
                             f"{START_CLEARANCE_M} m of the ground (raise home_position)")
        elevation = math.radians(self.leg.home_angle_deg)
        reach = self.platform.radius + self.leg.length * math.cos(elevation)
        low = self.home_position[2] + self.leg.length * math.sin(elevation)
        radius = self.quadrotor.radius
        phi = [math.radians(a) for a in self.attachment_azimuths_deg]
        for i, j in ((0, 1), (1, 2), (0, 2)):
            gap = 2.0 * reach * abs(math.sin(0.5 * (phi[i] - phi[j])))
            if gap < 2.0 * radius:
                raise ValueError(f"home: quadrotors {i} and {j} are {gap:.4g} m apart, less "
                                 f"than 2 x quadrotor.radius = {2 * radius:.4g} m (longer legs "
                                 "or a lower leg.home_angle_deg)")
        if low <= radius + START_CLEARANCE_M:
            raise ValueError(f"home: the quadrotors are at z = {low:.4g} m, below "
                             f"quadrotor.radius + {START_CLEARANCE_M} m (raise home_position)")
        if self.surface.enabled and self.surface.height >= tip:
            raise ValueError(f"surface.height={self.surface.height} m must lie below the "
                             f"tool tip at home (z = {tip:.4g} m): episodes start in the air")
        return self


def load_fpr_config(config: str | Path | Mapping[str, Any] | FprConfig | None = None,
                    **overrides: Any) -> FprConfig:
    """A validated :class:`FprConfig`: the prototype, a YAML path, or a dict merged over it.

    Args:
        config: A path to a YAML file, a dict merged over the prototype values, a ready
            :class:`FprConfig`, or ``None`` for the prototype.
        **overrides: Nested fragments merged last (``platform={"mass": 0.5}``).

    Raises:
        ValueError: naming the field, for unknown keys or values out of range.
    """
    if isinstance(config, FprConfig):
        data = config.model_dump()
    elif isinstance(config, (str, Path)):
        data = read_yaml(config)
    elif isinstance(config, Mapping):
        data = dict(config)
    elif config is None:
        data = {}
    else:
        raise TypeError(f"config must be a path, a dict or an FprConfig, got {config!r}")
    for key, value in overrides.items():
        data = deep_merge(data, {key: value})
    try:
        return FprConfig.model_validate(data)
    except ValidationError as err:
        raise validation_error_to_value_error(err, "FPR config") from None
