"""Gymnasium registration of the multilift ids, with lazy string entry points."""

from __future__ import annotations

import gymnasium

#: Gymnasium id -> (entry point, vector entry point).
ENV_IDS: dict[str, tuple[str, str | None]] = {
    "multilift/ACTS-v0": (
        "multilift.envs.systems.acts:ACTSEnv",
        "multilift.envs.systems.acts:make_vector_env",
    ),
    "multilift/FlyCrane-v0": (
        "multilift.envs.systems.flycrane:FlyCraneEnv",
        "multilift.envs.systems.flycrane:make_vector_env",
    ),
    "multilift/CableTeam-v0": (
        "multilift.envs.systems.cableteam:CableTeamSystemEnv",
        "multilift.envs.systems.cableteam:make_vector_env",
    ),
    "multilift/FPR-v0": (
        "multilift.envs.systems.fpr:FprEnv",
        "multilift.envs.systems.fpr:make_vector_env",
    ),
    "multilift/BearingFormation-v0": ("multilift.envs.systems.formation:BearingFormationEnv", None),
}


def register_envs() -> None:
    """Register every multilift id with Gymnasium (idempotent)."""
    for env_id, (entry_point, vector_entry_point) in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point=entry_point,
            vector_entry_point=vector_entry_point,
            # Episodes end on simulated time (the task's duration_s), not on a step
            # count, because the control rate is a constructor argument.
            max_episode_steps=None,
            disable_env_checker=False,
        )
