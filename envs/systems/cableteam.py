"""``multilift/CableTeam-v1``: a team of 2 to 8 quadrotors on a point mass or a plate."""

from __future__ import annotations

from collections.abc import Mapping
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from multilift.configs.cableteam_schema import (
    CableTeamSpec,
    load_team_spec,
    team_system_config,
)
from multilift.configs.schema import SystemConfig
from multilift.envs.core.base_env import TeamEnv
from multilift.envs.core.observation_layout import CoordinateBlock
from multilift.envs.core.scenario import load_scenario
from multilift.envs.core.vector_env import CableTeamVectorEnv
from multilift.envs.models.cable_team import PlateTeamModel, PointLoadTeamModel
from multilift.envs.models.rotations import quaternion_from_rotation, quats_to_rots

FloatArray = NDArray[np.float64]
#: Relative cutoff of the trim's pseudo-inverse: wrench directions W holds with less than
#: this fraction of its largest singular value (a perturbed plate's yaw) are not asked of it.
TRIM_RCOND = 0.05


class CableTeamSystemEnv(TeamEnv):
    """A symmetric team of n quadrotors, one cable each, carrying one load.

    ## Description
    ``n_quadrotors`` (2 to 8) ACTS quadrotors (1.05 kg, f_bar = 18 N) hold a load on one
    1 m cable each: a point mass (``load="point_mass"``, 0.65 kg, the ACTS paper's model
    with n cables) or a flat disc plate (``load="rigid_body"``, 0.65 kg, radius 0.3 m)
    with one anchor per quadrotor on its top face at the rim. The team is generated
    symmetric (:mod:`multilift.configs.cableteam_schema`): quadrotor i at azimuth
    360 i / n deg, every cable at ``cable_angle_deg`` (45 deg) from the vertical at home.
    Teams of four or more are redundant (n tensions, 3 load equations on a point mass):
    they can lose a quadrotor and still hold the load where the capacity margin says so.
    Backends, action levels and cables as ACTS-v1 (``rigid_body``, ``ideal_thrust``,
    ``analytic``).

    ## Action Space
    ``Box(-1, 1, (3 n,))`` (``(4 n,)`` at ``rotor``), per quadrotor, as ACTS-v1; a zero
    action is the trim (the static thrust share at home, minimum-norm tensions).

    ## Observation Space
    As ACTS-v1 with the team's coordinates: point mass X = [x_p, phi_1, theta_1, ...,
    theta_n] (k = 3 + 2n), plate q = [p_L, eta_L (ZYX), phi_1, theta_1, ..., theta_n]
    (k = 6 + 2n; the cable angles of each anchor-to-quadrotor vector, world frame):
    e_q (k), e_qdot (k), qddot_d (k), quadrotor positions relative to the load (3n, over
    cable length plus anchor radius), quadrotor velocities (3n), load velocity (3), thrust
    axes (3n; not at ``ideal_thrust``), the optional integral (3) and capacity-margin
    terms (1 + n). Size 3k + 9n + 3 (rigid-body quadrotors).

    ## Rewards
    As ACTS-v1: in [0, 1], 0 only on a crash; ``reward_angle`` is the kernel of the norm
    of all angle errors (the cable angles, and the plate's attitude).

    ## Starting State
    At rest at the reference's start, perturbed by +-2 cm on the load position and
    +-2 deg on every angle, cables taut, quadrotors trimmed. ``cableteam4/recovery`` starts
    it harsh instead (``task.harsh_start``, as ACTS-v1's).

    ## Episode End
    As ACTS-v1 (``crash:*``, ``diverged``, ``tracking_error``, ``time_limit``; ``slack``
    at ``fidelity="analytic"``).

    ## Info
    As ACTS-v1, with n cable tensions and thrusts (n, 3).

    ## Arguments
    ``n_quadrotors`` (2-8), ``load`` (``point_mass`` or ``rigid_body``),
    ``cable_angle_deg`` (deg, in (0, 80]), which override ``config`` (a YAML path holding
    a whole team spec, a dict merged over ``configs/cableteam.yaml``, or a
    :class:`~multilift.configs.cableteam_schema.CableTeamSpec`); ``payload_mass`` and
    ``cable_length`` set the spec's ``load_mass`` and ``cable_length`` before the home is
    generated; scenarios ``cableteam/<name>`` (default ``cableteam/hover``); the rest as
    ACTS-v1.

    ## Version History
    - v0: first release.
    """

    system = "cableteam"
    default_action_level = "thrust_vector"

    def __init__(self, *, n_quadrotors: int | None = None, load: str | None = None,
                 cable_angle_deg: float | None = None,
                 config: str | Path | Mapping[str, Any] | CableTeamSpec | None = None,
                 **kwargs: Any) -> None:
        """See the class docstring."""
        if isinstance(n_quadrotors, bool) or not isinstance(n_quadrotors, (int, type(None))):
            raise TypeError(f"n_quadrotors={n_quadrotors!r} must be an integer")
        scenario = load_scenario(kwargs.pop("scenario", None), self.system)
        # The team: the config, the scenario's system_config, then the keyword arguments.
        self.team = load_team_spec(load_team_spec(config, **scenario.system_config),
                                   n_quadrotors=n_quadrotors, load=load,
                                   cable_angle_deg=cable_angle_deg)
        n, plate = self.team.n_quadrotors, self.team.load == "rigid_body"
        load_names = ("x_L", "y_L", "z_L", "phi_L", "theta_L", "psi_L") if plate else (
            "x_p", "y_p", "z_p")
        self.coordinate_names = load_names + tuple(
            f"{a}_{i + 1}" for i in range(n) for a in ("phi", "theta"))
        self.angle_mask = np.array([False] * 3 + [True] * (len(load_names) - 3 + 2 * n))
        load_blocks = ((CoordinateBlock("load_position", 3, "m"),
                        CoordinateBlock("load_attitude", 3, "rad")) if plate
                       else (CoordinateBlock("load_position", 3, "m"),))
        self.observation_coordinates = load_blocks + (
            CoordinateBlock("cable_angle", 2, "rad", "quadrotor"),)
        super().__init__(config=self.team, scenario=scenario, **kwargs)

    def copy_config(self) -> CableTeamSpec:
        """The team spec (the system config is generated from it)."""
        return self.team

    @property
    def coordinate_system(self) -> str:
        """The point load's closed form (the ACTS paper's, any n), the plate's on a rigid load."""
        return "plate" if self.team.load == "rigid_body" else "point_load"

    def _load_config(self, config: Any, payload_mass: float | None,
                     cable_length: float | None) -> SystemConfig:
        """The system config generated from the team spec, with the mass and length set.

        The scenario's ``system_config`` holds team-spec fields here (merged in the
        constructor, as ``n_quadrotors: 6``).
        """
        try:
            spec = load_team_spec(config, load_mass=payload_mass, cable_length=cable_length)
        except ValueError as err:
            raise ValueError(f"payload_mass={payload_mass!r}, cable_length={cable_length!r}: "
                             f"{err}") from None
        return team_system_config(spec)

    @cached_property
    def nominal_model(self) -> PointLoadTeamModel | PlateTeamModel:
        """The team model of the nominal config (what the controller believes)."""
        return self._model(self.nominal_config())

    def _model(self, cfg: SystemConfig) -> PointLoadTeamModel | PlateTeamModel:
        if self.team.load == "rigid_body":
            return PlateTeamModel.from_config(cfg)
        return PointLoadTeamModel.from_config(cfg)

    def _home_coordinates(self, cfg: SystemConfig) -> FloatArray:
        spec = self.team
        angles = np.ravel([(2.0 * np.pi * i / spec.n_quadrotors, np.deg2rad(spec.cable_angle_deg))
                           for i in range(spec.n_quadrotors)])
        pose = np.asarray(spec.load_position, dtype=float)
        if spec.load == "rigid_body":
            pose = np.concatenate([pose, np.zeros(3)])
        return np.concatenate([pose, angles])

    def _positions_from_coordinates(
        self, q: FloatArray, cfg: SystemConfig
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        model = self._model(cfg)
        if isinstance(model, PlateTeamModel):
            quads, load_pos, rot = model.poses(q)
            return quads, load_pos, quaternion_from_rotation(rot)
        return model.quad_positions(q), np.asarray(q[:3]), np.array([1.0, 0.0, 0.0, 0.0])

    def coordinates(self, measurement: Mapping[str, FloatArray]) -> tuple[FloatArray, FloatArray]:
        """The team's coordinates and rates of a measured state, through the nominal model."""
        model = self.nominal_model
        if isinstance(model, PlateTeamModel):
            return model.configuration_and_rates(
                measurement["quad_pos"], measurement["quad_vel"], measurement["load_pos"],
                measurement["load_vel"], quats_to_rots(measurement["load_quat"]),
                measurement["load_omega"])
        return model.state_from_positions(measurement["quad_pos"], measurement["quad_vel"],
                                          measurement["load_pos"], measurement["load_vel"])

    def _static_thrusts(
        self, quad_pos: FloatArray, load_pos: FloatArray, load_quat: FloatArray
    ) -> FloatArray:
        """Trim thrusts (n, 3), N: the minimum-norm tensions of the wrench W can hold.

        A team's W is often rank deficient (two cables span a plane; a plate on fewer than
        six cables, or radial cables, which hold no yaw moment) or nearly so at a perturbed
        start: t = W^+ w with the singular values below :data:`TRIM_RCOND` of the largest
        left out, the least-squares tensions of the wrench the cables can give.
        """
        rot = quats_to_rots(load_quat)
        u = self.truth.cable_directions(quad_pos, load_pos, rot)
        W = self.truth.wrench_matrix(u, rot)
        tensions = np.linalg.pinv(W, rcond=TRIM_RCOND) @ self.truth.required_wrench()
        return self.truth.thrust_vectors(tensions, u)

    def kernel_model_params(self) -> FloatArray:
        """The plate's nominal anchors (n rows; at least 6, zero-padded), zeros otherwise."""
        params = super().kernel_model_params()
        model = self.nominal_model
        if isinstance(model, PlateTeamModel):
            params[: model.n] = model.anchors
        return params


def make_vector_env(num_envs: int = 1, **kwargs: Any) -> CableTeamVectorEnv:
    """Vector entry point of this system's id: ``num_envs`` copies stepped as one batch."""
    return CableTeamVectorEnv(CableTeamSystemEnv, num_envs, **kwargs)
