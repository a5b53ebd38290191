"""Gymnasium registration of the multilift ids, with lazy string entry points.

The ids are a view of :data:`~multilift.envs.core.system_spec.SYSTEM_SPECS` (which
imports nothing of the package, so registering stays free of MuJoCo).
"""

from __future__ import annotations

import gymnasium

from multilift.envs.core.system_spec import SYSTEM_SPECS

#: Gymnasium id -> (entry point, vector entry point).
ENV_IDS: dict[str, tuple[str, str | None]] = {
    spec.gym_id: (spec.entry_point, spec.vector_entry_point) for spec in SYSTEM_SPECS.values()}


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
