"""One description per system: its ids, entry points, coordinates and capabilities.

A system is one :class:`SystemSpec` in :data:`SYSTEM_SPECS`; every other table of
systems is a view of it (the Gymnasium ids of :mod:`~multilift.envs.registration`, the
multi-agent systems of :mod:`~multilift.envs.multiagent.registry`, the CLI's system
names, the runner's diagnostics, the step kernel's coordinate codes). What a system can
do is a :class:`Capabilities`, and a request beyond it is refused once, here
(:meth:`SystemSpec.require`), with the field and the systems that allow it.

The path from a spec to a running env: the spec names the env class (``entry_point``);
the env (:class:`~multilift.envs.core.base_env.TeamEnv`) builds its physics (a
:class:`~multilift.envs.core.physics.Physics`: the MuJoCo cable scene, the FPR's MuJoCo
tree or the analytic backend) and its task (observation layout, reward, termination)
from the system's config.

Entry points are ``module:attribute`` strings, imported on use, so that this module
imports nothing of the package: ``import multilift`` registers the ids from it without
importing MuJoCo, numpy or pydantic.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import import_module
from typing import Any

#: The step kernel's closed forms of controller coordinates, by name; the code is the
#: index. ``point_load``: X = [x_p, (phi_i, theta_i)] of a team on a point mass (the ACTS
#: paper's); ``anchor_pairs``: q = [p_L, eta_L, (alpha_i)] of a rigid load whose links meet
#: in pairs, each elevation measured about its pair's normal (the Fly-Crane's cable pairs;
#: the FPR's legs, with the hinge points as anchors and the radial directions as normals);
#: ``plate``: [p_L, eta_L, (phi_i, theta_i)] of one cable per anchor on a rigid load.
COORDINATE_FORMS = ("point_load", "anchor_pairs", "plate")


@dataclass(frozen=True)
class Capabilities:
    """What a system has and what its env can compute.

    Attributes:
        has_cables: Its links are cables (tensions, slack, cable length).
        has_load: It carries a load (load coordinates, the load's metrics and plots).
        analytic_backend: ``fidelity="analytic"`` (the taut-cable model) flies it.
        capacity_margin: ``compute_capacity_margin=True`` (the wrench analysis of its
            cables) is allowed.
        hinf_terms: ``compute_hinf=True`` (the H-infinity ratio's terms, eq. (11)).
    """

    has_cables: bool = True
    has_load: bool = True
    analytic_backend: bool = True
    capacity_margin: bool = True
    hinf_terms: bool = False


#: The options each capability gates (the argument named in a refusal).
_OPTION_OF = {"analytic_backend": "fidelity='analytic'",
              "capacity_margin": "compute_capacity_margin=True",
              "hinf_terms": "compute_hinf=True"}


@dataclass(frozen=True)
class SystemSpec:
    """A system: its ids, entry points, config, coordinates and capabilities.

    Attributes:
        key: The system's name in configs, scenarios (``acts/hover``) and the CLI.
        gym_id: Its Gymnasium id.
        multiagent_name: Its name in :func:`multilift.envs.parallel_env`.
        title: Its name in reports.
        entry_point: ``module:Class`` of its Gymnasium env.
        vector_entry_point: ``module:function`` of the id's vector entry point.
        batch_class: ``module:Class`` of its batch, built as
            ``Class(env_cls, num_envs, autoreset_mode=..., **kwargs)``.
        config_schema: ``module:Class`` of its config.
        coordinates: Its closed form of :data:`COORDINATE_FORMS` (an env may pick another
            for its team: a cable team on a plate), ``None`` outside the step kernel.
        local_views: How the multi-agent envs make local observations: ``load``
            (gathered by name from a load team's observation layout) or ``own_blocks``
            (block i of the team observation is agent i's).
        scenarios_are_configs: Its scenarios are whole configs (the formation's), not
            :class:`~multilift.envs.core.scenario.ScenarioConfig` overlays.
        capabilities: What it has and can compute.
        superseded: Its older Gymnasium ids, which ``gym_id`` replaced when the env's
            dynamics, spaces or reward changed (``CHANGELOG.md`` says what); a run
            recorded on one of them flies on ``gym_id`` (:func:`current_id`).
    """

    key: str
    gym_id: str
    multiagent_name: str
    title: str
    entry_point: str
    vector_entry_point: str
    config_schema: str
    coordinates: str | None
    batch_class: str = "multilift.envs.core.vector_env:CableTeamVectorEnv"
    local_views: str = "load"
    scenarios_are_configs: bool = False
    capabilities: Capabilities = Capabilities()
    superseded: tuple[str, ...] = ()

    def env_class(self) -> Any:
        """The Gymnasium env class (imported now)."""
        return load_entry_point(self.entry_point)

    def vector_class(self) -> Any:
        """The batch class (imported now)."""
        return load_entry_point(self.batch_class)

    def coordinate_code(self, form: str | None = None) -> int:
        """The step kernel's code of closed form ``form`` (default: the system's own).

        Raises:
            ValueError: for a form outside :data:`COORDINATE_FORMS`.
        """
        form = self.coordinates if form is None else form
        if form not in COORDINATE_FORMS:
            raise ValueError(f"{self.key}: coordinates={form!r} has no compiled closed form; "
                             f"allowed: {', '.join(COORDINATE_FORMS)}")
        return COORDINATE_FORMS.index(form)

    def diagnostics(self) -> dict[str, bool]:
        """The env arguments of the analyses its capabilities allow (the runner asks them)."""
        caps = self.capabilities
        out = {"compute_capacity_margin": True} if caps.capacity_margin else {}
        if caps.hinf_terms:
            out["compute_hinf"] = True
        return out

    def require(self, capability: str) -> None:
        """Refuse an option the system lacks, naming the option and who allows it.

        Args:
            capability: A field of :class:`Capabilities` that gates an option
                (``analytic_backend``, ``capacity_margin``, ``hinf_terms``).

        Raises:
            ValueError: the system lacks it.
        """
        if getattr(self.capabilities, capability):
            return
        allowed = [s.key for s in SYSTEM_SPECS.values() if getattr(s.capabilities, capability)]
        raise ValueError(f"{_OPTION_OF[capability]}: the {self.key} system has no "
                         f"{capability.replace('_', ' ')}{_why_not(self)}; allowed for "
                         f"{', '.join(allowed)}")


def _why_not(spec: SystemSpec) -> str:
    """What the system lacks, in the words of a refusal (empty for a cable team)."""
    caps = spec.capabilities
    if not caps.has_load:
        return " (no load, no links)"
    return "" if caps.has_cables else " (rigid legs: a kinematic tree, not cables)"


def load_entry_point(entry_point: str) -> Any:
    """The attribute a ``module:attribute`` string names (its module imported now)."""
    module, _, name = entry_point.partition(":")
    return getattr(import_module(module), name)


_SYSTEMS = "multilift.envs.systems"

#: Every system, by key (the order of ``multilift list`` and of the reports).
SYSTEM_SPECS: dict[str, SystemSpec] = {spec.key: spec for spec in (
    SystemSpec("acts", "multilift/ACTS-v1", "ACTS", "ACTS",
               f"{_SYSTEMS}.acts:ACTSEnv", f"{_SYSTEMS}.acts:make_vector_env",
               "multilift.configs.schema:SystemConfig", "point_load",
               superseded=("multilift/ACTS-v0",)),
    SystemSpec("flycrane", "multilift/FlyCrane-v1", "FlyCrane", "Fly-Crane",
               f"{_SYSTEMS}.flycrane:FlyCraneEnv", f"{_SYSTEMS}.flycrane:make_vector_env",
               "multilift.configs.schema:SystemConfig", "anchor_pairs",
               capabilities=Capabilities(hinf_terms=True),
               superseded=("multilift/FlyCrane-v0",)),
    SystemSpec("fpr", "multilift/FPR-v1", "FPR", "Flying Parallel Robot",
               f"{_SYSTEMS}.fpr:FprEnv", f"{_SYSTEMS}.fpr:make_vector_env",
               "multilift.configs.fpr_schema:FprConfig", "anchor_pairs",
               capabilities=Capabilities(has_cables=False, analytic_backend=False,
                                         capacity_margin=False),
               superseded=("multilift/FPR-v0",)),
    SystemSpec("formation", "multilift/BearingFormation-v0", "BearingFormation",
               "Bearing formations",
               f"{_SYSTEMS}.formation:BearingFormationEnv",
               f"{_SYSTEMS}.formation_vector:make_vector_env",
               "multilift.configs.formation_schema:FormationConfig", None,
               batch_class=f"{_SYSTEMS}.formation_vector:FormationVectorEnv",
               local_views="own_blocks", scenarios_are_configs=True,
               capabilities=Capabilities(has_cables=False, has_load=False,
                                         analytic_backend=False, capacity_margin=False)),
    SystemSpec("cableteam", "multilift/CableTeam-v1", "CableTeam", "Cable teams",
               f"{_SYSTEMS}.cableteam:CableTeamSystemEnv",
               f"{_SYSTEMS}.cableteam:make_vector_env",
               "multilift.configs.cableteam_schema:CableTeamSpec", "point_load",
               superseded=("multilift/CableTeam-v0",)),
)}


def get_spec(key: str) -> SystemSpec:
    """The spec of system ``key``.

    Raises:
        ValueError: for an unknown key, listing the known ones.
    """
    if key not in SYSTEM_SPECS:
        raise ValueError(f"system {key!r} is unknown; known: {', '.join(SYSTEM_SPECS)}")
    return SYSTEM_SPECS[key]


def spec_of_id(gym_id: str) -> SystemSpec:
    """The spec of Gymnasium id ``gym_id``.

    Raises:
        ValueError: for an id of no system, listing the known ones.
    """
    for spec in SYSTEM_SPECS.values():
        if spec.gym_id == gym_id:
            return spec
    raise ValueError(f"env id {gym_id!r} is no multilift system; known: "
                     f"{', '.join(s.gym_id for s in SYSTEM_SPECS.values())}")


def current_id(gym_id: str) -> str:
    """The id that flies a run recorded on ``gym_id``: itself, or the id that superseded it.

    Raises:
        ValueError: for an id of no system, listing the known ones.
    """
    for spec in SYSTEM_SPECS.values():
        if gym_id == spec.gym_id or gym_id in spec.superseded:
            return spec.gym_id
    raise ValueError(f"env id {gym_id!r} is no multilift system; known: "
                     f"{', '.join(s.gym_id for s in SYSTEM_SPECS.values())}")


def spec_of_multiagent_name(name: str) -> SystemSpec:
    """The spec of multi-agent system ``name`` (``ACTS``, ``BearingFormation``, ...).

    Raises:
        ValueError: for an unknown name, listing the known ones.
    """
    for spec in SYSTEM_SPECS.values():
        if spec.multiagent_name == name:
            return spec
    raise ValueError(f"multi-agent system {name!r} is unknown; known: "
                     f"{sorted(s.multiagent_name for s in SYSTEM_SPECS.values())}")


__all__ = ["COORDINATE_FORMS", "SYSTEM_SPECS", "Capabilities", "SystemSpec", "current_id",
           "get_spec",
           "load_entry_point", "spec_of_id", "spec_of_multiagent_name"]
