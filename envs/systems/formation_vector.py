"""Batched bearing formation: N copies of ``multilift/BearingFormation-v0`` stepped together.

``gymnasium.make_vec("multilift/BearingFormation-v0", num_envs=N,
vectorization_mode="vector_entry_point")`` returns a :class:`FormationVectorEnv`. Each copy
keeps its own :class:`~multilift.envs.systems.formation.BearingFormationEnv` (its MjData,
seed, noise stream, its reset); the physics of every copy (onboard loops and ``mj_step``)
runs in one numba ``prange`` (:class:`~multilift.envs.sim.formation_sim.FormationBatch`),
the post-step (bearings, ranges, field of view, observation, reward, termination) of every
copy in one compiled call
(:class:`~multilift.envs.systems.formation_kernel.FormationStage`), the same code a single
env runs on its one copy, so the batch equals N single envs bit for bit (tested). What
stays a Python loop over the copies: drawing each copy's sensing noise from its own
generator, and the resets.

Autoreset as :class:`~multilift.envs.core.vector_env.CableTeamVectorEnv`: ``NEXT_STEP``
by default (the step after a copy ended resets it, its action ignored, reward 0, and its
``info`` row describes the new episode's start); with ``SAME_STEP`` a copy that ends is
reset in the same step, its last observation in ``info["final_obs"]`` (rows where
``info["_final_obs"]``). ``info`` holds arrays: the single env's numbers stacked over the
copies (``time``, ``bearing_error``, ``visible`` (N, m), ``command`` (N, n, 4), the reward
terms, ...), ``termination`` (objects) and ``termination_code`` (int64).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from multilift.envs.core.termination import TERMINATION_CODES
from multilift.envs.core.vector_env import copy_seeds, parse_autoreset_mode
from multilift.envs.sim.formation_sim import FormationBatch
from multilift.envs.systems.formation import BearingFormationEnv

_TIME_LIMIT = TERMINATION_CODES["time_limit"]


class FormationVectorEnv(VectorEnv):
    """N copies of the bearing formation with the physics batched.

    Args:
        env_cls: The single env class (:class:`BearingFormationEnv`).
        num_envs: Number of copies N.
        autoreset_mode: ``NEXT_STEP`` or ``SAME_STEP`` (the enum or its name).
        **env_kwargs: Arguments of each copy (``scenario``, ``n_agents``, ...).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, env_cls: type[BearingFormationEnv], num_envs: int,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 **env_kwargs: Any) -> None:
        if (isinstance(num_envs, (bool, np.bool_)) or not isinstance(num_envs, (int, np.integer))
                or num_envs < 1):
            raise ValueError(f"num_envs={num_envs!r} must be an int >= 1")
        self.metadata = {**self.metadata, "autoreset_mode": parse_autoreset_mode(autoreset_mode)}
        env_kwargs.pop("render_mode", None)
        first = env_cls(**env_kwargs)
        # The copies take the first one's resolved config (no file read each).
        copy_kwargs: dict[str, Any] = {**env_kwargs, "config": first.config, "scenario": None}
        self.envs = [first] + [env_cls(**copy_kwargs) for _ in range(num_envs - 1)]
        self.num_envs = num_envs
        self._action_size = first.action_map.size
        self._obs_shape = (num_envs, first.n * first.agent_width)
        self.single_action_space = first.action_space
        self.single_observation_space = first.observation_space
        self.action_space = batch_space(first.action_space, num_envs)
        self.observation_space = batch_space(first.observation_space, num_envs)
        sims = [env.sim for env in self.envs]
        self.batch = FormationBatch(sims)
        self.stage = first.make_stage(sims, self.batch.command, self.batch.saturated)
        for e, env in enumerate(self.envs):
            env.bind(self.stage, e)
        self._all = np.arange(num_envs, dtype=np.int64)
        self._done = np.zeros(num_envs, dtype=bool)

    def reset(self, *, seed: int | list[int] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every copy; copy i gets ``seed + i``; ``info`` as arrays."""
        seeds = (seed if isinstance(seed, list) else
                 [None if seed is None else seed + i for i in range(self.num_envs)])
        for env, s in zip(self.envs, seeds, strict=True):
            env.reset(seed=s, options=options)
        self._done[:] = False
        return self.stage.obs.copy(), self.stage.info(self._all, self._done.copy())

    def reset_copies(self, copies: np.ndarray, *, seed: int | list[int] | None = None,
                     options: dict[str, Any] | None = None) -> np.ndarray:
        """Reset only copies ``copies`` (the others keep their episodes); their observations.

        As :meth:`CableTeamVectorEnv.reset_copies
        <multilift.envs.core.vector_env.CableTeamVectorEnv.reset_copies>` (same arguments,
        :func:`~multilift.envs.core.vector_env.copy_seeds`): a reset copy steps normally at
        the next :meth:`step`, not reset again by the autoreset.
        """
        rows, seeds = copy_seeds(copies, seed, self.num_envs)
        for e, s in zip(rows.tolist(), seeds, strict=True):
            self.envs[e].reset(seed=s, options=options)
        self._done[rows] = False
        return self.stage.obs[rows].copy()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                 np.ndarray, dict[str, Any]]:
        """Step every copy one control period (copies that ended last step reset)."""
        size = self._action_size
        a = np.asarray(actions, dtype=float)
        if a.shape != (self.num_envs, size):
            raise ValueError(f"actions shape {a.shape} must be ({self.num_envs}, {size})")
        if not np.all(np.isfinite(a)):
            raise ValueError("actions contain NaN or inf; allowed range is [-1, 1]")
        same_step = self.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
        resetting = np.zeros(self.num_envs, dtype=bool) if same_step else self._done.copy()
        live = np.flatnonzero(~resetting)
        stage, batch = self.stage, self.batch
        clipped = np.clip(a, -1.0, 1.0)
        if live.size:  # each copy's action map, physics and post-step, batched
            batch.command[live] = self.envs[0].action_map.to_physical(clipped[live])
            batch.saturated[live] = False
            batch.step(live)
            stage.effort_action[live] = clipped[live]
            for e in live:
                self.envs[e].before_post_step()
            stage.run(live)
        for e in np.flatnonzero(resetting):  # NEXT_STEP: its row is the new episode's start
            self.envs[e].reset()
        obs = stage.obs.copy()
        info = stage.info(self._all, np.any(clipped != a, axis=1) & ~resetting)
        code = info["termination_code"]
        code[resetting] = 0
        info["termination"][resetting] = None
        terminated = (code != 0) & (code != _TIME_LIMIT)
        truncated = code == _TIME_LIMIT
        rewards = np.where(resetting, 0.0, stage.reward)
        ended = terminated | truncated
        if same_step:
            if ended.any():
                info["final_obs"], info["_final_obs"] = obs.copy(), ended
                for k in np.flatnonzero(ended):
                    obs[k] = self.envs[k].reset()[0]
        else:
            self._done = ended
        return obs, rewards, terminated, truncated, info

    def close_extras(self, **kwargs: Any) -> None:
        """Close every copy."""
        for env in self.envs:
            env.close()


def make_vector_env(num_envs: int = 1, **kwargs: Any) -> FormationVectorEnv:
    """Vector entry point of ``multilift/BearingFormation-v0``: ``num_envs`` copies batched."""
    return FormationVectorEnv(BearingFormationEnv, num_envs, **kwargs)


__all__ = ["FormationVectorEnv", "make_vector_env"]
