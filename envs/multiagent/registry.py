"""Which single-agent env each multi-agent system is built on, and how its coordinates split.

Adding a system is one line in :data:`SYSTEMS`: its env class and how many of its
controller coordinates describe the load (first) and each agent (then, agent by agent);
a system without a load (bearing formations) names the ``own_blocks`` layout instead: its
team observation is already one block per agent, the agent's own state and sensing.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import import_module
from typing import Any


@dataclass(frozen=True)
class MultiAgentSystem:
    """A system of :func:`multilift.envs.parallel_env`.

    Attributes:
        entry_point: ``module:Class`` of its single-agent env (a ``CableTeamEnv``).
        load_coordinates: How many leading controller coordinates are the load's
            (``None``: all but the agents', see :meth:`load_coordinates_of`).
        coordinates_per_agent: Coordinates of each agent's own cable(s) or leg, after them.
        local: How local observations are made: ``load`` (gathered from a load team's
            observation, :class:`~multilift.envs.multiagent.observations.LocalObservation`)
            or ``own_blocks`` (block i of the team observation,
            :class:`~multilift.envs.multiagent.observations.OwnBlocks`).
    """

    entry_point: str
    load_coordinates: int | None = 0
    coordinates_per_agent: int = 0
    local: str = "load"

    def load_coordinates_of(self, env: Any) -> int:
        """The load's coordinates in ``env``: fixed, or (``None``) those the agents leave.

        A cable team's load has 3 (point mass) or 6 (plate) coordinates.
        """
        if self.load_coordinates is not None:
            return self.load_coordinates
        return int(env.angle_mask.size - env.action_map.n * self.coordinates_per_agent)

    def env_class(self) -> Any:
        """The single-agent env class (imported now)."""
        module, _, name = self.entry_point.partition(":")
        return getattr(import_module(module), name)


#: Multi-agent systems by name: ACTS X = [x_p, (phi_i, theta_i) per cable]; Fly-Crane
#: q = [p_L, eta_L, alpha_i per cable pair]; FPR x = [p, eta, theta_i per leg]; bearing
#: formation: own state and bearings; a cable team [load pose, (phi_i, theta_i) per cable].
SYSTEMS: dict[str, MultiAgentSystem] = {
    "ACTS": MultiAgentSystem("multilift.envs.systems.acts:ACTSEnv", 3, 2),
    "FlyCrane": MultiAgentSystem("multilift.envs.systems.flycrane:FlyCraneEnv", 6, 1),
    "FPR": MultiAgentSystem("multilift.envs.systems.fpr:FprEnv", 6, 1),
    "CableTeam": MultiAgentSystem("multilift.envs.systems.cableteam:CableTeamSystemEnv",
                                  None, 2),
    "BearingFormation": MultiAgentSystem("multilift.envs.systems.formation:BearingFormationEnv",
                                         local="own_blocks"),
}


def get_system(name: str) -> MultiAgentSystem:
    """Look up a multi-agent system, with an error listing the known ones."""
    if name not in SYSTEMS:
        raise ValueError(f"multi-agent system {name!r} is unknown; known: {sorted(SYSTEMS)}")
    return SYSTEMS[name]
