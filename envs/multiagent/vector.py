"""Batched multi-agent env: N teams stepped as one batch, arrays per agent.

:class:`CableTeamParallelVectorEnv` wraps the system's single-agent batch (its
``vector_entry_point``: :class:`~multilift.envs.core.vector_env.CableTeamVectorEnv`, every
copy's whole step in one numba ``prange``, or the formation's
:class:`~multilift.envs.systems.formation_vector.FormationVectorEnv`) and adds only numpy
over the batch: observations
``[num_envs, n_agents, obs_dim]`` (:class:`~multilift.envs.multiagent.team.TeamAdapter`,
the same code as the PettingZoo env), actions ``[num_envs, n_agents, act_dim]``, the
global state ``[num_envs, state_dim]`` (the single env's observation), rewards,
terminations and truncations ``[num_envs, n_agents]`` (every agent of a team ends
together). Autoreset as the single-agent batch: ``NEXT_STEP`` by default, ``SAME_STEP``
with the last observations in ``info["final_obs"]`` and ``info["final_state"]`` (rows
where ``info["_final_obs"]``). ``info`` holds the team arrays of the single-agent batch.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from multilift.envs.multiagent.registry import MultiAgentSystem
from multilift.envs.multiagent.team import TeamAdapter


class CableTeamParallelVectorEnv:
    """N copies of an n-agent team with batched stepping.

    Args:
        env_cls: The single-agent env class.
        system: The system's coordinate split.
        num_envs: Number of copies N.
        communication: As :class:`~multilift.envs.multiagent.parallel.CableTeamParallelEnv`.
        reward_mix: As :class:`~multilift.envs.multiagent.parallel.CableTeamParallelEnv`.
        autoreset_mode: ``NEXT_STEP`` or ``SAME_STEP``.
        **env_kwargs: Keyword arguments of each single env.
    """

    def __init__(self, env_cls: type, system: MultiAgentSystem, num_envs: int,
                 communication: Any = None, reward_mix: float = 0.0,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 **env_kwargs: Any) -> None:
        self.venv = system.vector_class()(env_cls, num_envs, autoreset_mode=autoreset_mode,
                                          **env_kwargs)
        self.autoreset_mode = self.venv.metadata["autoreset_mode"]
        self.envs = self.venv.envs
        self.num_envs = num_envs
        self.team = TeamAdapter(self.envs, system, communication, reward_mix)
        first = self.envs[0]
        self.n_agents = first.action_map.n
        self.possible_agents = [f"quad_{i}" for i in range(self.n_agents)]
        self.single_agent_observation_space = self.team.agent_observation_space
        self.single_agent_action_space = self.team.agent_action_space
        self.state_space = first.observation_space
        self.obs_dim = self.team.local.size
        self.act_dim = self.team.width
        self.state_dim = first.observation_space.shape[0]
        self._all = np.arange(num_envs, dtype=np.int64)
        self._none = np.zeros(0, dtype=np.int64)
        self._done = np.zeros(num_envs, dtype=bool)
        self._state = np.zeros((num_envs, self.state_dim), dtype=np.float32)

    def reset(self, *, seed: int | list[int] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every copy (copy i gets ``seed + i``); observations (N, n, d)."""
        team_obs, info = self.venv.reset(seed=seed, options=options)
        self._state[:] = team_obs
        self._done[:] = False
        return self.team.observe(team_obs, self._none, None), info

    def reset_copies(self, copies: np.ndarray, *, seed: int | list[int] | None = None,
                     options: dict[str, Any] | None = None) -> np.ndarray:
        """Reset only teams ``copies``; their local observations ``(len(copies), n, d)``.

        The other teams keep their episodes; a reset team steps normally at the next
        :meth:`step` (see :meth:`CableTeamVectorEnv.reset_copies
        <multilift.envs.core.vector_env.CableTeamVectorEnv.reset_copies>`, same arguments),
        its links restart as at :meth:`reset`, and :meth:`state` holds its new state.
        """
        rows = np.asarray(copies, dtype=np.int64).reshape(-1)
        self._state[rows] = self.venv.reset_copies(rows, seed=seed, options=options)
        self._done[rows] = False
        return self.team.observe(self._state, self._none, rows)[rows]

    def state(self) -> np.ndarray:
        """Global states (N, state_dim): each copy's single-env observation."""
        return self._state.copy()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                 np.ndarray, dict[str, Any]]:
        """Step every copy with actions (N, n, act_dim); see the module docstring."""
        a = np.asarray(actions, dtype=float)
        shape = (self.num_envs, self.n_agents, self.act_dim)
        if a.shape != shape:
            raise ValueError(f"actions shape {a.shape} must be {shape}")
        resetting = self._done.copy()  # NEXT_STEP: these copies reset instead of stepping
        same_step = self.autoreset_mode == AutoresetMode.SAME_STEP
        stepped = self._all if same_step else np.flatnonzero(~resetting)
        self.team.draw_drops(stepped)
        team_obs, reward, terminated, truncated, info = self.venv.step(a.reshape(
            self.num_envs, -1))
        rewards = self.team.rewards(reward, a, terminated)
        if same_step:
            ended = terminated | truncated
            if ended.any():
                final = info["final_obs"]
                info["final_obs"] = self.team.observe(final, self._all, self._none)
                info["final_state"] = final
                self.team.observe(team_obs, self._none, np.flatnonzero(ended))
            local = self.team.observe(team_obs, self._none, self._none) if ended.any() else (
                self.team.observe(team_obs, self._all, self._none))
        else:
            local = self.team.observe(team_obs, stepped, np.flatnonzero(resetting))
            rewards[resetting] = 0.0
            self._done = terminated | truncated
        self._state[:] = team_obs
        n = self.n_agents
        return (local, rewards, np.repeat(terminated[:, None], n, axis=1),
                np.repeat(truncated[:, None], n, axis=1), info)

    def close(self) -> None:
        """Close every copy."""
        self.venv.close()
