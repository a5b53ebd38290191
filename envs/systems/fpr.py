"""``multilift/FPR-v1``: the Flying Parallel Robot, a platform on three quadrotor legs."""

from __future__ import annotations

from collections.abc import Mapping
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from multilift.configs.fpr_schema import FprConfig, load_fpr_config
from multilift.envs.core.base_env import TeamEnv
from multilift.envs.core.observation_layout import CoordinateBlock
from multilift.envs.core.vector_env import CableTeamVectorEnv
from multilift.envs.models.fpr import FprModel, reduced_state
from multilift.envs.models.rotations import quats_to_rots, rotation_from_quaternion
from multilift.envs.sim.fpr_simulation import FprSimulation

FloatArray = NDArray[np.float64]


class FprEnv(TeamEnv):
    """Flying Parallel Robot (Six et al. 2018; Liu, Fantoni, Chriette, Six 2022).

    ## Description
    A moving platform (0.30 kg), three rigid 0.60 m legs on revolute joints at the
    platform, and a quadrotor (1.05 kg, 18 N) on a spherical joint at each leg's end,
    simulated as one exact kinematic tree (the platform on a free joint, the legs on
    hinges, the quadrotors on ball joints; no loop constraints). The task is to make
    x = [p, eta, theta] follow a reference: the platform position p (m), its ZYX Euler
    angles eta and the three leg elevations theta (the paper's internal configuration).
    A 0.15 m tool under the platform carries the end effector; with
    ``config={"surface": {"enabled": True}}`` a plate below it can be pushed on
    (``fpr/contact``). Prototype values: :mod:`multilift.configs.fpr_schema`.

    ## Action Space
    ``Box(-1, 1, (9,))`` (``(12,)`` at ``rotor``), per quadrotor, at the chosen
    ``action_level``: ``thrust_vector`` (default, N: the impedance controller's f_i),
    ``acceleration``, ``velocity`` or ``rotor``, mapped as in ACTS-v1. A zero action is
    the trim: the thrusts f = J^-T g(q) that hold the home configuration (eq. 9 at rest).

    ## Observation Space
    As FlyCrane-v1's (57 entries for rigid bodies): e_x (9: position x10 per m, angles
    rad), e_xdot (9), xddot_d (9), quadrotor positions relative to the platform (9, over
    platform radius plus leg length), quadrotor velocities (9), platform velocity (3),
    thrust axes (9); optionally the low-passed position error (3).
    The named table of the env's entries: ``env.unwrapped.describe_observation()``.

    ## Rewards
    As ACTS-v1, in [0, 1] and 0 only on a crash: ``reward_alive``, ``reward_position``,
    ``reward_position_coarse`` (kernels of the platform position error),
    ``reward_angle`` and ``reward_angle_coarse`` (kernels of |[e_eta, e_theta]|, the
    platform attitude and leg angles), ``reward_effort``.

    ## Starting State
    At rest at the reference's start (+-2 cm, +-2 deg), quadrotors in the trim attitude
    of their static thrust.

    ## Episode End
    ``terminated`` on a crash (quadrotor-quadrotor, quadrotor-ground, platform-ground
    contact, divergence, farther than ``max_position_error_m`` from the reference);
    ``truncated`` at the task's ``duration_s``; ``info["termination"]`` says which.

    ## Info
    As ACTS-v1 (no cables: ``cable_tension`` is empty), plus ``leg_angle`` (3,), rad,
    ``tool_force`` (N, normal contact force on the tool tip) and ``external_wrench``
    (6,): the true force (N, world) and torque (N m, world, about the platform centre)
    on the platform from the scenario's disturbance and the contact.

    ## Arguments
    As ACTS-v1, with ``config`` a path, a dict merged over the prototype of
    :class:`~multilift.configs.fpr_schema.FprConfig`, or an FprConfig; scenarios
    ``fpr/<name>`` (default ``fpr/hover``); ``payload_mass`` sets the platform mass;
    ``cable_length`` is refused (the legs are rigid: ``config={"leg": {"length": ...}}``).
    ``compute_capacity_margin`` is refused (no cables). A scenario's ``model_error``
    scales the nominal platform mass (``payload_mass_scale``), quadrotor mass and leg
    length (``cable_length_scale``).

    ## Version History
    - v0: first release.
    """

    system = "fpr"
    angle_mask = np.array([False] * 3 + [True] * 6)
    observation_coordinates = (CoordinateBlock("platform_position", 3, "m"),
                               CoordinateBlock("platform_attitude", 3, "rad"),
                               CoordinateBlock("leg_angle", 1, "rad", "quadrotor"))
    coordinate_names = ("x", "y", "z", "phi", "theta", "psi", "theta_1", "theta_2", "theta_3")
    default_action_level = "thrust_vector"
    simulation_class = FprSimulation
    sim: FprSimulation  # no analytic backend (its spec's capabilities)

    def _load_config(self, config: Any, payload_mass: float | None,
                     cable_length: float | None) -> FprConfig:
        if cable_length is not None:
            raise ValueError(f"cable_length={cable_length!r}: the FPR has rigid legs and no "
                             "cables; set config={'leg': {'length': ...}} instead")
        rnd = self.scenario.randomization
        if rnd.cable_length_scale != (1.0, 1.0):
            raise ValueError("scenario.randomization.cable_length_scale: the FPR has no cables")
        cfg = load_fpr_config(config, **self.scenario.system_config)
        if payload_mass is not None:
            try:
                cfg = load_fpr_config(cfg, platform={"mass": float(payload_mass)})
            except ValueError as err:
                raise ValueError(f"payload_mass={payload_mass!r}: {err}") from None
        return cfg

    def _truth_model(self, cfg: FprConfig) -> FprModel:
        return FprModel.from_config(cfg)

    @cached_property
    def nominal_model(self) -> FprModel:
        """The FPR model of the nominal config (what the controller believes)."""
        return FprModel.from_config(self.nominal_config())

    # The FPR's config is an FprConfig, not the cable teams' SystemConfig (3 overrides).
    def nominal_config(self) -> FprConfig:  # type: ignore[override]
        """Truth with the scenario's model errors (platform mass, quadrotor mass, leg length)."""
        err = self.scenario.model_error
        cfg = self.config
        return load_fpr_config(cfg, platform={"mass": cfg.platform.mass * err.payload_mass_scale},
                               quadrotor={"mass": cfg.quadrotor.mass * err.quad_mass_scale},
                               leg={"length": cfg.leg.length * err.cable_length_scale})

    def _observation_reach(self) -> float:
        """Platform radius plus leg length (m): quadrotor positions are observed over it."""
        cfg = self.config
        return cfg.platform.radius + cfg.leg.length

    def _home_coordinates(self, cfg: FprConfig) -> FloatArray:  # type: ignore[override]
        return np.concatenate([cfg.home_position, np.zeros(3),
                               np.full(3, np.deg2rad(cfg.leg.home_angle_deg))])

    def _positions_from_coordinates(
        self, q: FloatArray, cfg: FprConfig  # type: ignore[override]  # an FprConfig
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        q10, _, _ = reduced_state(q, np.zeros(9))
        return FprModel.from_config(cfg).quadrotor_positions(q10), q10[:3], q10[3:7]

    def _static_thrusts(
        self, quad_pos: FloatArray, load_pos: FloatArray, load_quat: FloatArray
    ) -> FloatArray:
        """Thrusts (3, 3), N, holding the configuration at rest: J^T f = g(q) (eq. 9)."""
        x, _ = self.truth.coordinates(quad_pos, np.zeros((3, 3)), load_pos, np.zeros(3),
                                      rotation_from_quaternion(load_quat), np.zeros(3))
        q10 = np.concatenate([load_pos, np.asarray(load_quat) / np.linalg.norm(load_quat),
                              x[6:]])
        return self.truth.static_thrusts(q10)

    def kernel_model_params(self) -> FloatArray:
        """The nominal hinge points r_i and radial directions e_r,i (6, 3), platform frame."""
        model = self.nominal_model
        return np.concatenate([model.attach, model.radial])

    def coordinates(self, measurement: Mapping[str, FloatArray]) -> tuple[FloatArray, FloatArray]:
        """The coordinates [p, eta, theta] and their rates of a measured state (batch dims)."""
        return self.nominal_model.coordinates(
            measurement["quad_pos"], measurement["quad_vel"], measurement["load_pos"],
            measurement["load_vel"], quats_to_rots(measurement["load_quat"]),
            measurement["load_omega"])

    def external_wrench(self) -> FloatArray:
        """True force (N, world) and torque (N m, world, about the platform centre) (6,).

        The scenario's disturbance on the platform, and the tool's contact force (normal
        to the horizontal plate, at the tip).
        """
        return self.sim.external_wrench()

    def _info(self, scalars: list[float]) -> dict[str, Any]:
        info = super()._info(scalars)
        sim = self.sim
        info["leg_angle"] = sim.leg_angles()
        info["tool_force"] = force = sim.tool_force()
        info["external_wrench"] = sim.external_wrench(force)
        return info


def make_vector_env(num_envs: int = 1, **kwargs: Any) -> CableTeamVectorEnv:
    """Vector entry point of this system's id: ``num_envs`` copies stepped as one batch."""
    return CableTeamVectorEnv(FprEnv, num_envs, **kwargs)
