"""Which single-agent env each multi-agent system is built on, and how its views are made.

Adding a system is one line in :data:`SYSTEMS`: its env class (whose named observation
layout says which entries are the load's and which each agent's) and, for a system
without a load (bearing formations), the ``own_blocks`` layout: its team observation is
already one block per agent, the agent's own state and sensing.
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
        local: How local observations are made: ``load`` (gathered by name from a load
            team's observation layout,
            :class:`~multilift.envs.multiagent.observations.LocalObservation`)
            or ``own_blocks`` (block i of the team observation,
            :class:`~multilift.envs.multiagent.observations.OwnBlocks`).
    """

    entry_point: str
    local: str = "load"

    def env_class(self) -> Any:
        """The single-agent env class (imported now)."""
        module, _, name = self.entry_point.partition(":")
        return getattr(import_module(module), name)


#: Multi-agent systems by name: ACTS X = [x_p, (phi_i, theta_i) per cable]; Fly-Crane
#: q = [p_L, eta_L, alpha_i per cable pair]; FPR x = [p, eta, theta_i per leg]; a cable
#: team [load pose, (phi_i, theta_i) per cable] (each env's ``observation_coordinates``);
#: bearing formation: own state and bearings.
SYSTEMS: dict[str, MultiAgentSystem] = {
    "ACTS": MultiAgentSystem("multilift.envs.systems.acts:ACTSEnv"),
    "FlyCrane": MultiAgentSystem("multilift.envs.systems.flycrane:FlyCraneEnv"),
    "FPR": MultiAgentSystem("multilift.envs.systems.fpr:FprEnv"),
    "CableTeam": MultiAgentSystem("multilift.envs.systems.cableteam:CableTeamSystemEnv"),
    "BearingFormation": MultiAgentSystem("multilift.envs.systems.formation:BearingFormationEnv",
                                         local="own_blocks"),
}


def get_system(name: str) -> MultiAgentSystem:
    """Look up a multi-agent system, with an error listing the known ones."""
    if name not in SYSTEMS:
        raise ValueError(f"multi-agent system {name!r} is unknown; known: {sorted(SYSTEMS)}")
    return SYSTEMS[name]
