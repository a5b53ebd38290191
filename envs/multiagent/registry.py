"""The multi-agent systems: a view of :data:`~multilift.envs.core.system_spec.SYSTEM_SPECS`.

A system's multi-agent name, its single-agent env, its batch and how its local views are
made (``local_views``: ``load`` gathers them by name from a load team's observation
layout; ``own_blocks`` takes block i of a team observation that is already one block per
agent, the bearing formation's) are fields of its
:class:`~multilift.envs.core.system_spec.SystemSpec`.
"""

from __future__ import annotations

from multilift.envs.core.system_spec import SYSTEM_SPECS, SystemSpec, spec_of_multiagent_name

#: Multi-agent systems by name: ACTS X = [x_p, (phi_i, theta_i) per cable]; Fly-Crane
#: q = [p_L, eta_L, alpha_i per cable pair]; FPR x = [p, eta, theta_i per leg]; a cable
#: team [load pose, (phi_i, theta_i) per cable] (each env's ``observation_coordinates``);
#: bearing formation: own state and bearings.
SYSTEMS: dict[str, SystemSpec] = {spec.multiagent_name: spec for spec in SYSTEM_SPECS.values()}


def get_system(name: str) -> SystemSpec:
    """Look up a multi-agent system, with an error listing the known ones."""
    return spec_of_multiagent_name(name)
