"""Registry of baselines: name -> system, action level and a builder from the nominal config.

Builders import their controller lazily, so listing the registry is cheap.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from multilift.configs.schema import SystemConfig
from multilift.controllers.base import Controller


@dataclass(frozen=True)
class ControllerSpec:
    """A registered baseline.

    Attributes:
        name: Registry name (``backstepping``).
        system: The system it flies (``acts``).
        action_level: The env action level it outputs.
        description: One line for ``multilift list``.
        build: ``build(nominal_config, gain_overrides) -> Controller`` (a
            :class:`SystemConfig`, or a :class:`FormationConfig` for ``formation``).
        chooses_shape: It flies its own cable angles, not the reference's (so a cable
            off its reference angle is no loss of control).
    """

    name: str
    system: str
    action_level: str
    description: str
    build: Callable[[Any, Mapping[str, Any] | None], Controller]
    chooses_shape: bool = False


def _acts_backstepping(cfg: SystemConfig, gains: Mapping[str, Any] | None) -> Controller:
    from multilift.controllers.acts_backstepping import ACTSBackstepping
    from multilift.envs.models.acts import ACTSModel

    return ACTSBackstepping.from_config(ACTSModel.from_config(cfg), gains)


def _acts_backstepping_gamma(cfg: SystemConfig, gains: Mapping[str, Any] | None
                             ) -> Controller:
    from multilift.controllers.acts_backstepping_gamma import ACTSBacksteppingGamma

    return ACTSBacksteppingGamma.from_config(cfg, gains)


def _team_backstepping(cfg: SystemConfig, gains: Mapping[str, Any] | None) -> Controller:
    from multilift.controllers.pair_backstepping import PairBackstepping
    from multilift.controllers.team_backstepping import TeamBackstepping
    from multilift.envs.models.cable_team import PointLoadTeamModel

    if cfg.load.type != "point_mass":
        raise ValueError("no baseline flies a cable team on a plate (load='rigid_body'): "
                         "the team backstepping needs load='point_mass'")
    model = PointLoadTeamModel.from_config(cfg)
    # Two cables span a plane only: the pair's load across it is flown by the tilt.
    team = PairBackstepping if model.n == 2 else TeamBackstepping
    return team.from_config(model, gains)


def _team_backstepping_informed(cfg: SystemConfig, gains: Mapping[str, Any] | None
                                ) -> Controller:
    from multilift.controllers.team_backstepping_informed import InformedTeamBackstepping
    from multilift.envs.models.cable_team import PointLoadTeamModel

    if cfg.load.type != "point_mass":
        raise ValueError("the informed team backstepping needs load='point_mass'")
    return InformedTeamBackstepping.from_config(PointLoadTeamModel.from_config(cfg),
                                                cfg.quadrotor.max_thrust, gains)


def _flycrane_robust(cfg: SystemConfig, gains: Mapping[str, Any] | None) -> Controller:
    from multilift.controllers.flycrane_robust import FlyCraneRobustController
    from multilift.envs.models.flycrane import FlyCraneModel

    return FlyCraneRobustController.from_config(FlyCraneModel.from_config(cfg), gains)


def _fpr_impedance(cfg: Any, gains: Mapping[str, Any] | None) -> Controller:
    from multilift.controllers.fpr_impedance import FprImpedance
    from multilift.envs.models.fpr import FprModel

    return FprImpedance.from_config(FprModel.from_config(cfg), cfg.quadrotor.max_thrust, gains)


def _bearing_gradient(cfg: Any, gains: Mapping[str, Any] | None) -> Controller:
    from multilift.controllers.bearing_gradient import BearingGradient

    return BearingGradient.from_config(cfg, gains)


def _bearing_mpc(cfg: Any, gains: Mapping[str, Any] | None) -> Controller:
    from multilift.controllers.bearing_mpc import BearingMPC

    return BearingMPC.from_config(cfg, gains)


def _decentralized(base: Callable[[SystemConfig, Mapping[str, Any] | None], Controller],
                   system: str, neighbours: bool, camera: bool = False
                   ) -> Callable[[SystemConfig, Mapping[str, Any] | None], Controller]:
    """Builder of one copy of ``base`` per quadrotor (communicating, or NC: desired states).

    ``camera``: each agent sees the load through the paper's virtual camera by default.
    """
    def build(cfg: SystemConfig, gains: Mapping[str, Any] | None) -> Controller:
        from multilift.controllers.decentralized import (
            PAPER_CAMERA,
            DecentralizedController,
            split_options,
        )

        base_gains, options = split_options(gains)
        if camera:
            options["camera"] = {**PAPER_CAMERA, **(options.get("camera") or {})}
        options["communication"] = {"neighbours": neighbours,
                                    **(options.get("communication") or {})}
        return DecentralizedController(base(cfg, base_gains), system, **options)

    return build


CONTROLLERS: dict[str, ControllerSpec] = {
    spec.name: spec
    for spec in (
        ControllerSpec(
            "backstepping", "acts", "thrust_vector",
            "ACTS backstepping on the inverse dynamic model (Erskine et al.)", _acts_backstepping,
        ),
        ControllerSpec(
            "backstepping-gamma", "acts", "thrust_vector",
            "ACTS backstepping, cable angles shaped online for the largest capacity margin",
            _acts_backstepping_gamma, chooses_shape=True,
        ),
        ControllerSpec(
            "team-backstepping", "cableteam", "thrust_vector",
            "ACTS backstepping for n quadrotors on a point mass, minimum-norm tensions "
            "(a pair: the load across the cables' plane by its tilt)",
            _team_backstepping,
        ),
        ControllerSpec(
            "team-backstepping-informed", "cableteam", "thrust_vector",
            "team backstepping told which quadrotor failed: load re-allocated to the others",
            _team_backstepping_informed, chooses_shape=True,
        ),
        ControllerSpec(
            "team-backstepping-decentralized", "cableteam", "thrust_vector",
            "one team backstepping per quadrotor, the others' states communicated",
            _decentralized(_team_backstepping, "cableteam", True),
        ),
        ControllerSpec(
            "team-backstepping-nc", "cableteam", "thrust_vector",
            "one team backstepping per quadrotor, the others' desired states (NC)",
            _decentralized(_team_backstepping, "cableteam", False),
        ),
        ControllerSpec(
            "robust-kinematic", "flycrane", "velocity",
            "Fly-Crane robust kinematic controller, H-inf tuned (Sanalitra et al.)",
            _flycrane_robust,
        ),
        ControllerSpec(
            "backstepping-decentralized", "acts", "thrust_vector",
            "one backstepping per quadrotor, the others' states communicated",
            _decentralized(_acts_backstepping, "acts", True),
        ),
        ControllerSpec(
            "backstepping-nc", "acts", "thrust_vector",
            "one backstepping per quadrotor, the others' desired states (NC)",
            _decentralized(_acts_backstepping, "acts", False),
        ),
        ControllerSpec(
            "robust-kinematic-decentralized", "flycrane", "velocity",
            "one robust kinematic controller per quadrotor, states communicated",
            _decentralized(_flycrane_robust, "flycrane", True),
        ),
        ControllerSpec(
            "robust-kinematic-nc", "flycrane", "velocity",
            "one robust kinematic controller per quadrotor, desired states (NC)",
            _decentralized(_flycrane_robust, "flycrane", False),
        ),
        ControllerSpec(
            "impedance", "fpr", "thrust_vector",
            "FPR impedance control on a momentum-based wrench observer (Liu et al.)",
            _fpr_impedance,
        ),
        ControllerSpec(
            "decentralized-c", "fpr", "thrust_vector",
            "FPR C-controller: impedance per quadrotor, leg states shared, onboard camera",
            _decentralized(_fpr_impedance, "fpr", True, camera=True),
        ),
        ControllerSpec(
            "decentralized-nc", "fpr", "thrust_vector",
            "FPR NC-controller: impedance per quadrotor, others' desired states, camera",
            _decentralized(_fpr_impedance, "fpr", False, camera=True),
        ),
        ControllerSpec(
            "bearing-gradient", "formation", "velocity",
            "bearing-rigidity gradient, v* and yaw rate (Schiano et al. 2016)",
            _bearing_gradient,
        ),
        ControllerSpec(
            "bearing-mpc", "formation", "velocity",
            "bearing formation MPC on OSQP, decentralized (Erskine et al. 2021)", _bearing_mpc,
        ),
    )
}


def get_controller_spec(name: str) -> ControllerSpec:
    """Look up a baseline by name, with a clear error listing the known ones."""
    if name not in CONTROLLERS:
        raise ValueError(f"controller {name!r} is unknown; known: {sorted(CONTROLLERS)}")
    return CONTROLLERS[name]
