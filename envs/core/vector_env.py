"""Batched fast path: N copies of a system env stepped together in compiled threads.

``gymnasium.make_vec("multilift/ACTS-v0", num_envs=64,
vectorization_mode="vector_entry_point")`` returns a :class:`CableTeamVectorEnv`. Each
copy keeps its own :class:`~multilift.envs.core.base_env.CableTeamEnv` (its MjData, seed,
scenario state), but a step does no Python per copy for the physics: the whole step of
every copy (action map, onboard loops, ``mj_step``, state, coordinates, observation,
errors, reward terms) runs in one numba ``prange`` over their MjData, each copy in one
thread, through the same compiled per-copy code as a single env
(:class:`~multilift.envs.core.step_kernel.StepKernel`), so the physics and the observations
equal those of N single envs bit for bit (tested).

Autoreset follows Gymnasium's ``NEXT_STEP`` mode by default: the step after a copy ended
resets it (its action is ignored) and returns its first observation. With
``autoreset_mode=AutoresetMode.SAME_STEP`` a copy that ends is reset in the same step; its
last observation is in ``info["final_obs"]`` (rows where ``info["_final_obs"]``) and the
returned row is the new episode's first (what stable-baselines3 expects). ``info`` holds arrays
(``time``, ``position_error_m``, ``angle_error_rad``, ``cable_tension``, the reward terms,
``saturated``, and with ``compute_capacity_margin=True`` ``capacity_margin`` and
``reward_capacity_margin``, computed in the compiled step). Each copy's
``measurement()``, ``reference()`` and ``true_coordinates()`` stay current.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from multilift.envs.core import kernel_layout as kl
from multilift.envs.core import step_kernel as sk
from multilift.envs.core.base_env import CableTeamEnv
from multilift.envs.core.task_terms import termination_reason


class CableTeamVectorEnv(VectorEnv):
    """N copies of one system env with batched, multi-threaded stepping.

    Args:
        env_cls: The single env class (``ACTSEnv``, ``FlyCraneEnv``).
        num_envs: Number of copies N.
        **env_kwargs: Arguments of each copy (``scenario``, ``action_level``, ...).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        env_cls: type[CableTeamEnv],
        num_envs: int,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **env_kwargs: Any,
    ) -> None:
        if (isinstance(num_envs, (bool, np.bool_)) or not isinstance(num_envs, (int, np.integer))
                or num_envs < 1):
            raise ValueError(f"num_envs={num_envs!r} must be an int >= 1")
        mode = AutoresetMode(autoreset_mode)
        if mode == AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode must be NEXT_STEP or SAME_STEP")
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        env_kwargs.pop("render_mode", None)
        env_kwargs.setdefault("compute_capacity_margin", False)
        first = env_cls(**env_kwargs)
        # The copies take the first one's resolved config and scenario (no file read each).
        copy_kwargs = {**env_kwargs, "config": first.config, "scenario": first.scenario}
        self.envs = [first] + [env_cls(**copy_kwargs) for _ in range(num_envs - 1)]
        self.num_envs = num_envs
        self.single_action_space = first.action_space
        self.single_observation_space = first.observation_space
        self.action_space = batch_space(first.action_space, num_envs)
        self.observation_space = batch_space(first.observation_space, num_envs)
        self._kernel = sk.StepKernel(self.envs)
        for e, env in enumerate(self.envs):
            env.attach_kernel(self._kernel, e)
        self._done = np.zeros(num_envs, dtype=bool)
        self._has_disturbance = first.scenario.disturbance.active

    # ------------------------------------------------------------------ API
    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every copy; copy i gets ``seed + i``."""
        seeds = (seed if isinstance(seed, list) else
                 [None if seed is None else seed + i for i in range(self.num_envs)])
        obs = np.stack([env.reset(seed=s, options=options)[0]
                        for env, s in zip(self.envs, seeds, strict=True)])
        self._done[:] = False
        return obs, {}

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every copy one control period (copies that ended last step reset)."""
        envs, first = self.envs, self.envs[0]
        a = np.asarray(actions, dtype=float)
        if a.shape != (self.num_envs, first.action_map.size):
            raise ValueError(
                f"actions shape {a.shape} must be ({self.num_envs}, {first.action_map.size})"
            )
        if not np.all(np.isfinite(a)):
            raise ValueError("actions contain NaN or inf; allowed range is [-1, 1]")
        kern = self._kernel
        kern.actions[:] = a
        if self._has_disturbance:
            for env in envs:
                env._apply_disturbances()
        if first.faults.motor:
            for env in envs:
                env.faults.apply()
        if not first._constant_reference:
            time = kern.state[:, 0]  # the clocks as the kernel read them after the last step,
            for _ in range(kern.n_substeps):  # advanced as MuJoCo advances them
                time = time + first.sim.timestep
            ref = first.trajectory(time)
            kern.ref[:, 0], kern.ref[:, 1], kern.ref[:, 2] = ref.pos, ref.vel, ref.acc
        if not kern.ideal:  # not for copies that reset instead: a single env draws none
            for e in np.flatnonzero(~self._done):
                envs[e].draw_noise(kern.noise[e])
        if kern.run(kern.all_rows) == kl.STATUS_SINGULAR:
            bad = np.flatnonzero(kern.status == kl.STATUS_SINGULAR).tolist()
            raise ValueError(f"copies {bad}: the measured state has no coordinates (singular "
                             "kinematic Jacobian)")
        obs, rewards, terminated, truncated, info = self._post_step()
        if self.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP:
            ended = terminated | truncated
            if ended.any():
                info["final_obs"], info["_final_obs"] = obs.copy(), ended
                for e in np.flatnonzero(ended):
                    obs[e] = self.envs[e].reset()[0]
            return obs, rewards, terminated, truncated, info
        obs, rewards, terminated, truncated = self._autoreset(obs, rewards, terminated,
                                                              truncated)
        return obs, rewards, terminated, truncated, info

    def _post_step(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        kern = self._kernel
        sc = kern.scalars
        info = {
            "time": kern.state[:, 0].copy(), "position_error_m": sc[:, kl.S_POSITION_ERROR].copy(),
            "angle_error_rad": sc[:, kl.S_ANGLE_ERROR].copy(),
            "cable_tension": kern.state[:, self.envs[0].tension_slice].copy(),
            "saturated": (sc[:, kl.S_SATURATED] > 0) | (sc[:, kl.S_ACTION_CLIPPED] > 0),
            "reward_alive": sc[:, kl.S_REWARD_ALIVE].copy(),
            "reward_position": sc[:, kl.S_REWARD_POSITION].copy(),
            "reward_position_coarse": sc[:, kl.S_REWARD_POSITION_COARSE].copy(),
            "reward_angle": sc[:, kl.S_REWARD_ANGLE].copy(),
            "reward_angle_coarse": sc[:, kl.S_REWARD_ANGLE_COARSE].copy(),
            "reward_effort": sc[:, kl.S_REWARD_EFFORT].copy(),
        }
        if kern.margin:
            gamma = sc[:, kl.S_CAPACITY_MARGIN].copy()
            for e in np.flatnonzero(np.isnan(gamma)):  # the support-function method
                gamma[e] = self.envs[e].capacity_margin()
            info["capacity_margin"] = gamma
            info["reward_capacity_margin"] = sc[:, kl.S_REWARD_CAPACITY_MARGIN].copy()
        terminated, truncated = sc[:, kl.S_CRASHED] > 0, sc[:, kl.S_TRUNCATED] > 0
        reasons = np.full(self.num_envs, None, dtype=object)
        for e in np.flatnonzero(terminated | truncated):
            reasons[e] = termination_reason(sc[e])
        info["termination"] = reasons
        return kern.obs.copy(), sc[:, kl.S_REWARD].copy(), terminated, truncated, info

    def _autoreset(
        self, obs: np.ndarray, rewards: np.ndarray, terminated: np.ndarray,
        truncated: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        for e in np.flatnonzero(self._done):
            obs[e] = self.envs[e].reset()[0]
            rewards[e], terminated[e], truncated[e] = 0.0, False, False
        self._done = terminated | truncated
        return obs, rewards, terminated, truncated

    def close_extras(self, **kwargs: Any) -> None:
        """Close every copy."""
        for env in self.envs:
            env.close()


__all__ = ["CableTeamVectorEnv"]
