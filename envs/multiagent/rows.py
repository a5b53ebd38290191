"""One agent per row: what a parameter-shared policy sees, in training and in evaluation.

A shared policy is one network applied to every agent. Its input, one row per agent, is
the agent's local observation (:mod:`~multilift.envs.multiagent.observations`), then
optionally

- ``agent_id``: a one-hot of the agent's index (n entries), the documented way to let a
  shared network specialise per agent (independent policies in one network);
- ``state``: the team's global state (the single env's observation), for a centralized
  critic; the actor of :class:`multilift.training.ma_vec_env.CentralCriticPolicy` masks
  these columns out, so actions depend on the local part only.

:class:`RowLayout` builds the rows of N teams, :class:`TeamRowsWrapper` gives a single
env rows ``(n, D)`` as its observation (the same :class:`TeamAdapter` as the PettingZoo
env, communication included), and :class:`SharedTeamPolicy` flies a per-row policy in it
by joining the agents' actions into the team's action, in agent order.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray


class RowLayout:
    """Columns of a row: local observation, optional one-hot, optional global state.

    Args:
        n: Agents per team.
        local_low: Bounds of each agent's local observation (n, d).
        local_high: Upper bounds (n, d).
        state_space: The global state's space (the single env's observation space).
        agent_id: Append the one-hot of the agent's index.
        state: Append the global state.
    """

    def __init__(self, n: int, local_low: NDArray[np.float32], local_high: NDArray[np.float32],
                 state_space: gym.spaces.Box, agent_id: bool = False,
                 state: bool = False) -> None:
        self.n, self.agent_id, self.state = n, bool(agent_id), bool(state)
        self.local_size = local_low.shape[1]
        lows, highs = [local_low[0]], [local_high[0]]
        if self.agent_id:
            lows.append(np.zeros(n, np.float32))
            highs.append(np.ones(n, np.float32))
        #: Leading columns that an actor may see (local observation and one-hot).
        self.actor_columns = int(sum(a.size for a in lows))
        if self.state:
            lows.append(state_space.low.astype(np.float32))
            highs.append(state_space.high.astype(np.float32))
        low, high = np.concatenate(lows), np.concatenate(highs)
        # The shared space must hold every agent's row: take the union of their bounds.
        if self.local_size:
            low[:self.local_size] = local_low.min(axis=0)
            high[:self.local_size] = local_high.max(axis=0)
        #: The space of one row.
        self.space = gym.spaces.Box(low, high, dtype=np.float32)
        self.size = low.size
        self._eye = np.eye(n, dtype=np.float32)

    def __call__(self, local: NDArray[np.float32],
                 state: NDArray[np.float32]) -> NDArray[np.float32]:
        """Rows (N, n, D) of local observations (N, n, d) and global states (N, S)."""
        num = local.shape[0]
        parts = [local.astype(np.float32, copy=False)]
        if self.agent_id:
            parts.append(np.broadcast_to(self._eye, (num, self.n, self.n)))
        if self.state:
            parts.append(np.broadcast_to(state[:, None, :].astype(np.float32),
                                         (num, self.n, state.shape[1])))
        return np.concatenate(parts, axis=2) if len(parts) > 1 else parts[0].copy()


def layout_of(team: Any, state_space: gym.spaces.Box,
              options: Mapping[str, Any]) -> RowLayout:
    """The :class:`RowLayout` of a :class:`TeamAdapter` under the ``multi_agent`` options."""
    return RowLayout(team.n, team.local.low, team.local.high, state_space,
                     agent_id=bool(options.get("agent_id", False)),
                     state=bool(options.get("centralized_critic", False)))


class TeamRowsWrapper(gym.Wrapper):
    """A single-agent env whose observation is one row per agent, ``(n, D)``.

    The action stays the team's joint action (the agents' actions concatenated). Local
    observations, links and drops are those of the PettingZoo env
    (:class:`~multilift.envs.multiagent.team.TeamAdapter` on this env).

    Args:
        env: A single-agent env of a multi-agent system (e.g. from ``gym.make``).
        options: The run's ``multi_agent`` block: ``system``, ``communication``,
            ``reward_mix``, ``agent_id``, ``centralized_critic``.
    """

    def __init__(self, env: gym.Env, options: Mapping[str, Any]) -> None:
        super().__init__(env)
        from multilift.envs.multiagent.registry import get_system
        from multilift.envs.multiagent.team import TeamAdapter

        u = env.unwrapped
        self.team = TeamAdapter([u], get_system(options["system"]),
                                options.get("communication"), options.get("reward_mix", 0.0))
        assert isinstance(u.observation_space, gym.spaces.Box)  # a TeamEnv's
        self.layout = layout_of(self.team, u.observation_space, options)
        n = self.team.n
        #: One agent's row and action (what the shared policy was trained on).
        self.agent_observation_space = self.layout.space
        self.agent_action_space = self.team.agent_action_space
        self.observation_space = gym.spaces.Box(
            np.repeat(self.layout.space.low[None], n, 0),
            np.repeat(self.layout.space.high[None], n, 0), dtype=np.float32)
        self._rows = np.zeros(1, dtype=np.int64)
        self._none = np.zeros(0, dtype=np.int64)

    def _out(self, obs: NDArray[np.float32], stepped: bool) -> NDArray[np.float32]:
        team_obs = np.asarray(obs, dtype=np.float32)[None]
        local = self.team.observe(team_obs, self._rows if stepped else self._none,
                                  self._none if stepped else None)
        return self.layout(local, team_obs)[0]

    def reset(self, **kwargs: Any) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Reset the env and the links; rows (n, D)."""
        obs, info = self.env.reset(**kwargs)
        return self._out(obs, stepped=False), info

    def step(self, action: Any) -> tuple[NDArray[np.float32], SupportsFloat, bool, bool,
                                         dict[str, Any]]:
        """Step with the joint action; rows (n, D) and the team's reward."""
        self.team.draw_drops(self._rows)
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._out(obs, stepped=True), reward, terminated, truncated, info


class SharedTeamPolicy:
    """A per-agent policy (``predict`` on rows) flying a :class:`TeamRowsWrapper` env.

    Each agent's row goes through the same policy; the actions (n, width) are joined into
    the team's action (n * width,).

    Args:
        policy: Anything with SB3's ``predict`` (a trained model), on one row per agent.
    """

    def __init__(self, policy: Any) -> None:
        self.policy = policy
        self.observation_space = getattr(policy, "observation_space", None)
        self.action_space = getattr(policy, "action_space", None)

    def predict(self, observation: NDArray[np.float32], state: Any = None,
                episode_start: Any = None,
                deterministic: bool = True) -> tuple[NDArray[np.float32], Any]:
        """The joint action of rows (n, D)."""
        actions, state = self.policy.predict(observation, state, episode_start, deterministic)
        return np.asarray(actions).reshape(-1), state
