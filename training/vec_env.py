"""stable-baselines3 ``VecEnv`` over the batched fast path.

SB3's ``DummyVecEnv`` steps copies one by one in Python; this adapter hands PPO (or any
SB3 algorithm) the compiled, multi-threaded batch of
:class:`~multilift.envs.core.vector_env.CableTeamVectorEnv` instead, with SB3's conventions:
same-step autoreset, ``info["terminal_observation"]`` and ``info["TimeLimit.truncated"]``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from multilift.envs.core.vector_env import CableTeamVectorEnv
from multilift.evaluation.residual import residual_vector_env


class BatchedVecEnv(VecEnv):
    """SB3 VecEnv of ``num_envs`` copies of a multilift env id, stepped as one batch.

    Args:
        env_id: A multilift id with a batched entry point (``multilift/ACTS-v1``,
            ``multilift/FlyCrane-v1``, ``multilift/FPR-v1``).
        num_envs: Number of copies.
        seed: Copy i is reset with ``seed + i``.
        residual: Fly a residual policy over a baseline run for all copies at once: the
            keyword arguments of :func:`~multilift.evaluation.residual.residual_vector_env`
            (``controller``, ``scale``, ``policy_repeat``, ``gains``); ``None`` for none.
        **env_kwargs: Env arguments (``scenario``, ``action_level``, ``fidelity``...).
    """

    def __init__(self, env_id: str, num_envs: int, seed: int | None = None,
                 residual: Mapping[str, Any] | None = None, **env_kwargs: Any) -> None:
        venv = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                            autoreset_mode=AutoresetMode.SAME_STEP, **env_kwargs)
        if not isinstance(venv.unwrapped, CableTeamVectorEnv):
            raise ValueError(f"{env_id} has no multilift batched entry point")
        self.venv: Any = venv.unwrapped
        if residual is not None:
            self.venv = residual_vector_env(self.venv, **residual)
        self._seed = seed
        self._actions: np.ndarray | None = None
        super().__init__(num_envs, self.venv.single_observation_space,
                         self.venv.single_action_space)

    def reset(self) -> np.ndarray:
        """Reset every copy (seeds ``seed + i`` on the first reset)."""
        obs, _ = self.venv.reset(seed=self._seed)
        self._seed = None
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions of the next step."""
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step the batch; copies that end are reset in the same step."""
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for e in np.flatnonzero(dones):
            infos[e]["terminal_observation"] = info["final_obs"][e]
            infos[e]["TimeLimit.truncated"] = bool(truncated[e] and not terminated[e])
            infos[e]["termination"] = info["termination"][e]
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        """Close the copies."""
        self.venv.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        """Attribute of each selected copy."""
        return [getattr(self.venv.envs[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        """Set an attribute on each selected copy."""
        for i in self._get_indices(indices):
            setattr(self.venv.envs[i], attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None,
                   **method_kwargs: Any) -> list[Any]:
        """Call a method of each selected copy."""
        return [getattr(self.venv.envs[i], method_name)(*method_args, **method_kwargs)
                for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        """Copies are plain multilift envs: never wrapped."""
        return [False for _ in self._get_indices(indices)]

    def seed(self, seed: int | None = None) -> Sequence[None | int]:
        """Seed the next reset (copy i gets ``seed + i``)."""
        self._seed = seed
        return [None if seed is None else seed + i for i in range(self.num_envs)]
