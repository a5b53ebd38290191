"""Multi-agent (PettingZoo) envs of every system, one agent per quadrotor.

:func:`parallel_env` gives a PettingZoo ``ParallelEnv`` and :func:`parallel_vec_env` N
copies stepped in the compiled batch with arrays ``[num_envs, n_agents, ...]``; both are
built on the single-agent env (same arguments, simulation, step kernel, task, reward and
termination). Systems are listed in :data:`~multilift.envs.multiagent.registry.SYSTEMS`.
"""

from __future__ import annotations

from typing import Any

from multilift.envs.multiagent.episode import with_max_cycles
from multilift.envs.multiagent.parallel import CableTeamParallelEnv
from multilift.envs.multiagent.registry import SYSTEMS, get_system
from multilift.envs.multiagent.vector import CableTeamParallelVectorEnv


def parallel_env(name: str, max_cycles: int | None = None,
                 **kwargs: Any) -> CableTeamParallelEnv:
    """The PettingZoo ``ParallelEnv`` of system ``name``.

    ``"ACTS"``, ``"FlyCrane"``, ``"FPR"``, ``"CableTeam"`` or ``"BearingFormation"``.

    Args:
        name: A key of :data:`SYSTEMS`.
        max_cycles: Episode length in control periods (PettingZoo's convention): every
            agent truncates after that many steps (``info["termination"] ==
            "time_limit"``); ``None`` keeps the scenario's ``task.duration_s``.
        **kwargs: The single env's keyword arguments, plus ``communication``,
            ``reward_mix``, ``agent_reward_weights``, ``agent_id`` (append a one-hot of
            the agent's index to its local observation; off by default) and
            ``render_mode`` (:class:`CableTeamParallelEnv`).
    """
    system = get_system(name)
    env_cls = system.env_class()
    return CableTeamParallelEnv(env_cls, system,
                                **with_max_cycles(env_cls.system, kwargs, max_cycles))


def parallel_vec_env(name: str, num_envs: int, max_cycles: int | None = None,
                     **kwargs: Any) -> CableTeamParallelVectorEnv:
    """N teams of system ``name`` stepped as one batch (arrays ``[num_envs, n_agents, ...]``).

    Args:
        name: A key of :data:`SYSTEMS`.
        num_envs: Number of copies.
        max_cycles: As :func:`parallel_env`.
        **kwargs: As :func:`parallel_env` (no rendering), plus ``autoreset_mode``.
    """
    system = get_system(name)
    env_cls = system.env_class()
    return CableTeamParallelVectorEnv(env_cls, system, num_envs,
                                      **with_max_cycles(env_cls.system, kwargs, max_cycles))


__all__ = ["SYSTEMS", "CableTeamParallelEnv", "CableTeamParallelVectorEnv",
           "parallel_env", "parallel_vec_env"]
