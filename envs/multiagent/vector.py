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
together, except an agent that fails alone). Autoreset as the single-agent batch:
``NEXT_STEP`` by default, ``SAME_STEP`` with the last observations in ``info["final_obs"]``
and ``info["final_state"]`` (rows where ``info["_final_obs"]``). ``info`` holds the team
arrays of the single-agent batch.

Agents that fail alone (:mod:`~multilift.envs.multiagent.lives`: a quadrotor lost to a
motor fault): PettingZoo's batched convention has no removal, so arrays keep n agents and
a dead agent's rows are masked: ``info["alive"]`` (N, n) says which agents are alive
after the step, ``terminations[e, i]`` is true from the step agent i dies until its
team's episode ends, its rewards are 0, its actions are ignored (the trim is flown), its
observations go on (the physics does) and are to be masked by ``alive``;
``info["agent_termination_code"]`` (N, n) says why each agent ended (0 while alive;
``agent:motor_lost``, or the team's code when the team's episode ended). A reset makes
every agent of the copy alive again.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from multilift.envs.core.system_spec import SystemSpec
from multilift.envs.multiagent.team import TeamAdapter


class CableTeamParallelVectorEnv:
    """N copies of an n-agent team with batched stepping.

    Args:
        env_cls: The single-agent env class.
        system: The system's coordinate split.
        num_envs: Number of copies N.
        communication: As :class:`~multilift.envs.multiagent.parallel.CableTeamParallelEnv`.
        reward_mix: As :class:`~multilift.envs.multiagent.parallel.CableTeamParallelEnv`.
        agent_reward_weights: As
            :class:`~multilift.envs.multiagent.parallel.CableTeamParallelEnv`.
        agent_id: As :class:`~multilift.envs.multiagent.parallel.CableTeamParallelEnv`.
        autoreset_mode: ``NEXT_STEP`` or ``SAME_STEP``.
        **env_kwargs: Keyword arguments of each single env.
    """

    def __init__(self, env_cls: type, system: SystemSpec, num_envs: int,
                 communication: Any = None, reward_mix: float = 0.0,
                 agent_reward_weights: Any = None, agent_id: bool = False,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 **env_kwargs: Any) -> None:
        self.venv = system.vector_class()(env_cls, num_envs, autoreset_mode=autoreset_mode,
                                          **env_kwargs)
        self.autoreset_mode = self.venv.metadata["autoreset_mode"]
        self.envs = self.venv.envs
        self.num_envs = num_envs
        self.team = TeamAdapter(self.envs, system, communication, reward_mix,
                                agent_reward_weights, agent_id)
        first = self.envs[0]
        self.n_agents = first.action_map.n
        self.possible_agents = [f"quad_{i}" for i in range(self.n_agents)]
        self.single_agent_observation_space = self.team.agent_observation_space
        self.single_agent_action_space = self.team.agent_action_space
        self.state_space = first.observation_space
        self.obs_dim = self.team.agent_observation_space.shape[0]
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
        self.team.lives.reset()
        return self.team.observe(team_obs, self._none, None), info

    def reset_copies(self, copies: np.ndarray, *, seed: int | list[int] | None = None,
                     options: dict[str, Any] | None = None) -> np.ndarray:
        """Reset only teams ``copies``; their local observations ``(len(copies), n, d)``.

        The other teams keep their episodes; a reset team steps normally at the next
        :meth:`step` (see :meth:`CableTeamVectorEnv.reset_copies
        <multilift.envs.core.vector_env.CableTeamVectorEnv.reset_copies>`, same arguments),
        its links restart as at :meth:`reset`, every agent is alive again, and
        :meth:`state` holds its new state.
        """
        rows = np.asarray(copies, dtype=np.int64).reshape(-1)
        self._state[rows] = self.venv.reset_copies(rows, seed=seed, options=options)
        self._done[rows] = False
        self.team.lives.reset(rows)  # every agent of a reset team is alive again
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
        lives = self.team.lives
        lives.reset(np.flatnonzero(resetting))
        a = lives.ignore_dead(a)
        self.team.draw_drops(stepped)
        team_obs, reward, terminated, truncated, info = self.venv.step(a.reshape(
            self.num_envs, -1))
        ended = terminated | truncated
        last_obs = team_obs
        if same_step and ended.any():
            last_obs = np.where(ended[:, None], info["final_obs"], team_obs)
        lives.update(stepped)
        rewards = self.team.rewards(reward, a, terminated, last_obs)
        alive = lives.alive.copy()
        codes = np.where(alive & ended[:, None], info["termination_code"][:, None],
                         lives.codes)
        info["alive"], info["agent_termination_code"] = alive, codes
        if same_step:
            if ended.any():
                final = info["final_obs"]
                info["final_obs"] = self.team.observe(final, self._all, self._none)
                info["final_state"] = final
                self.team.observe(team_obs, self._none, np.flatnonzero(ended))
                lives.reset(np.flatnonzero(ended))
            local = self.team.observe(team_obs, self._none, self._none) if ended.any() else (
                self.team.observe(team_obs, self._all, self._none))
        else:
            local = self.team.observe(team_obs, stepped, np.flatnonzero(resetting))
            rewards[resetting] = 0.0
            self._done = ended
        self._state[:] = team_obs
        return (local, rewards, terminated[:, None] | ~alive, truncated[:, None] & alive, info)

    def close(self) -> None:
        """Close every copy."""
        self.venv.close()
