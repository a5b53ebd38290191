"""stable-baselines3 ``VecEnv`` over the batched multi-agent env: one row per (copy, agent).

:class:`MultiAgentVecEnv` hands an SB3 algorithm N teams of n agents as ``N * n`` rows,
row ``e * n + i`` being agent i of copy e (its own row of
:class:`~multilift.envs.multiagent.rows.RowLayout`, its own reward), so that one policy
learns from every agent (parameter sharing). It follows SB3's conventions: all rows of a
team end together and the team is reset in the same step (``SAME_STEP`` autoreset of
:func:`multilift.envs.parallel_vec_env`), ``info["terminal_observation"]`` is the row's
last observation and ``info["TimeLimit.truncated"]`` says the episode was cut by time. An
agent lost alone (its quadrotor's motors failed) keeps its row until its team ends, with
reward 0 (``info["alive"]`` of the batched env masks it).

Centralized critic: SB3's PPO feeds one observation to one features extractor per head,
and both heads' MLPs take the same width. :class:`CentralCriticPolicy` therefore keeps the
widths and masks: every row carries the global state, the critic sees the whole row, the
actor sees the same row with the state columns set to zero (so its action depends on the
local observation only, as at deployment).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from multilift.envs.multiagent.rows import RowLayout, layout_of


class MultiAgentVecEnv(VecEnv):
    """SB3 VecEnv whose rows are the (copy, agent) pairs of a batched multi-agent env.

    Args:
        inner: A batched multi-agent env with ``SAME_STEP`` autoreset (arrays
            ``[num_envs, n_agents, ...]``, ``state()``, ``info["final_obs"]`` and
            ``info["final_state"]``), e.g. :func:`multilift.envs.parallel_vec_env`.
        layout: The columns of a row.
        seed: Copy e is reset with ``seed + e`` on the first reset.
    """

    def __init__(self, inner: Any, layout: RowLayout, seed: int | None = None) -> None:
        if AutoresetMode(inner.autoreset_mode) != AutoresetMode.SAME_STEP:
            raise ValueError("the multi-agent adapter needs autoreset_mode=SAME_STEP")
        self.inner, self.layout = inner, layout
        self.copies, self.n = inner.num_envs, inner.n_agents
        self.width = inner.act_dim
        self._seed = seed
        self._actions: np.ndarray | None = None
        self.render_mode = None
        super().__init__(self.copies * self.n, layout.space, inner.single_agent_action_space)

    def _rows(self, local: np.ndarray, state: np.ndarray) -> np.ndarray:
        return self.layout(local, state).reshape(self.num_envs, self.layout.size)

    def reset(self) -> np.ndarray:
        """Reset every team (copy e gets ``seed + e`` on the first reset)."""
        local, _ = self.inner.reset(seed=self._seed)
        self._seed = None
        return self._rows(local, self.inner.state())

    def step_async(self, actions: np.ndarray) -> None:
        """Store the rows' actions (N * n, width) of the next step."""
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step every team; teams that end are reset in the same step."""
        assert self._actions is not None
        actions = self._actions.reshape(self.copies, self.n, self.width)
        local, rewards, terminated, truncated, info = self.inner.step(actions)
        obs = self._rows(local, self.inner.state())
        # A team ends when every agent has (an agent lost alone ends before its team).
        ended = (terminated | truncated).all(axis=1)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if ended.any():
            final = self.layout(info["final_obs"], info["final_state"])
            for e in np.flatnonzero(ended):
                cut = bool(truncated[e].any())  # the team's time limit, not a crash
                for i in range(self.n):
                    row = infos[e * self.n + i]
                    row["terminal_observation"] = final[e, i]
                    row["TimeLimit.truncated"] = cut
                    row["termination"] = info["termination"][e]
        dones = np.repeat(ended, self.n)
        return obs, rewards.reshape(-1).astype(np.float32), dones, infos

    def close(self) -> None:
        """Close the copies."""
        self.inner.close()

    def _copies(self, indices: Any) -> list[int]:
        return [r // self.n for r in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        """Attribute of the copy of each selected row."""
        return [getattr(self.inner.envs[e], attr_name) for e in self._copies(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        """Set an attribute on the copy of each selected row."""
        for e in dict.fromkeys(self._copies(indices)):
            setattr(self.inner.envs[e], attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None,
                   **method_kwargs: Any) -> list[Any]:
        """Call a method of the copy of each selected row."""
        return [getattr(self.inner.envs[e], method_name)(*method_args, **method_kwargs)
                for e in self._copies(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        """Copies are plain multilift envs: never wrapped."""
        return [False for _ in self._get_indices(indices)]

    def seed(self, seed: int | None = None) -> Sequence[None | int]:
        """Seed the next reset (copy e gets ``seed + e``), one entry per row."""
        self._seed = seed
        return [None if seed is None else seed + r // self.n for r in range(self.num_envs)]


class MaskedFlatten(BaseFeaturesExtractor):
    """The row with every column from ``keep`` on set to zero (same width)."""

    mask: th.Tensor  # a buffer (register_buffer)

    def __init__(self, observation_space: gym.spaces.Box, keep: int) -> None:
        super().__init__(observation_space, int(np.prod(observation_space.shape)))
        mask = th.zeros(self.features_dim)
        mask[:keep] = 1.0
        self.register_buffer("mask", mask)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        """Masked features."""
        return th.flatten(observations, 1) * self.mask


class CentralCriticPolicy(ActorCriticPolicy):
    """PPO's actor-critic with a centralized critic (module docstring).

    Args:
        *args: As ``ActorCriticPolicy``.
        actor_columns: Leading columns of a row the actor sees (local observation and
            one-hot); the rest (the global state) only the critic sees.
        **kwargs: As ``ActorCriticPolicy`` (``share_features_extractor`` is forced off).
    """

    def __init__(self, *args: Any, actor_columns: int, **kwargs: Any) -> None:
        self.actor_columns = int(actor_columns)
        kwargs["share_features_extractor"] = False
        super().__init__(*args, **kwargs)
        assert isinstance(self.observation_space, gym.spaces.Box)  # the rows' Box
        self.pi_features_extractor = MaskedFlatten(self.observation_space, self.actor_columns)
        self.features_extractor = self.pi_features_extractor

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["actor_columns"] = self.actor_columns
        return data


def make_multiagent_vec_env(cfg: Any) -> MultiAgentVecEnv:
    """The adapter of a training config with a ``multi_agent`` block."""
    from multilift.envs import parallel_vec_env

    ma = cfg.multi_agent
    inner = parallel_vec_env(ma.system, cfg.n_envs, communication=ma.communication,
                             reward_mix=ma.reward_mix,
                             agent_reward_weights=ma.agent_reward_weights,
                             autoreset_mode=AutoresetMode.SAME_STEP,
                             **cfg.env_kwargs)
    layout = layout_of(inner.team, inner.state_space, ma.model_dump())
    return MultiAgentVecEnv(inner, layout, seed=cfg.seed)
