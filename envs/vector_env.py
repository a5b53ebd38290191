"""Batched fast path: N copies of a system env stepped together in compiled threads.

``gymnasium.make_vec("multilift/ACTS-v0", num_envs=64,
vectorization_mode="vector_entry_point")`` returns a :class:`CableTeamVectorEnv`. Each
copy keeps its own :class:`~multilift.envs.base_env.CableTeamEnv` (its MjData, seed,
scenario state), but a step does no Python per copy for the physics: the onboard
loops and ``mj_step`` of all copies run in one numba ``prange`` over their MjData
(:func:`~multilift.envs.sim.inner_loop.run_substeps_batch`), each copy's control period
in one thread. Observations and rewards are then computed for the whole batch at once
by the same functions the single env uses (:class:`StateLayout`, the system's
``coordinates``, :func:`observation_vector`, :func:`reward_terms`), so the physics and
the observations equal those of N single envs (tested).

Autoreset follows Gymnasium's ``NEXT_STEP`` mode by default: the step after a copy ended
resets it (its action is ignored) and returns its first observation. With
``autoreset_mode=AutoresetMode.SAME_STEP`` a copy that ends is reset in the same step; its
last observation is in ``info["final_obs"]`` (rows where ``info["_final_obs"]``) and the
returned row is the new episode's first (what stable-baselines3 expects). ``info`` holds arrays
(``time``, ``position_error_m``, ``angle_error_rad``, ``cable_tension``, the reward terms,
``saturated``); the capacity margin is not computed on this path, and the copies'
``measurement()`` and ``reference()`` (what a classical controller reads) are not
maintained: fly baselines through single envs.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from multilift.envs.base_env import (
    MAX_TRACKING_ERROR_M,
    CableTeamEnv,
    observation_vector,
    reward_terms,
    wrap_angles,
)
from multilift.envs.measurement import add_noise
from multilift.envs.sim import inner_loop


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
        if num_envs < 1:
            raise ValueError(f"num_envs={num_envs} must be >= 1")
        mode = AutoresetMode(autoreset_mode)
        if mode == AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode must be NEXT_STEP or SAME_STEP")
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        env_kwargs.pop("render_mode", None)
        env_kwargs.setdefault("compute_capacity_margin", False)
        self.envs = [env_cls(**env_kwargs) for _ in range(num_envs)]
        first = self.envs[0]
        self.num_envs = num_envs
        self.single_action_space = first.action_space
        self.single_observation_space = first.observation_space
        self.action_space = batch_space(first.action_space, num_envs)
        self.observation_space = batch_space(first.observation_space, num_envs)
        self._bind_batch_arrays()
        self._done = np.zeros(num_envs, dtype=bool)
        dist = first.scenario.disturbance
        self._has_disturbance = any(
            any(v) for v in (dist.low_level_force_n, dist.quad_force_n, dist.load_force_n)
        )

    def _bind_batch_arrays(self) -> None:
        """Make each copy's kernel arrays views into batch arrays (no gather per step)."""
        sims = [env.sim for env in self.envs]
        s0 = sims[0]
        n = s0.n
        self._command = np.zeros((self.num_envs,) + s0._command.shape)
        self._bias = np.zeros((self.num_envs, n, 3))
        self._observer = np.zeros((self.num_envs, n, 9))
        self._saturated = np.zeros((self.num_envs, n), dtype=np.bool_)
        for e, sim in enumerate(sims):
            self._observer[e] = sim._observer
            sim._command, sim.bias_force = self._command[e], self._bias[e]
            sim._observer, sim.saturated = self._observer[e], self._saturated[e]
        self._model = s0.model  # every copy compiled the same spec: identical models
        self._datas = [sim.data for sim in sims]
        self._data_ptrs = np.array([sim.data._address for sim in sims], dtype=np.int64)
        self._field_ptrs = np.array(
            [[sim.data.qpos.ctypes.data, sim.data.qvel.ctypes.data, sim.data.ctrl.ctypes.data]
             for sim in sims], dtype=np.int64,
        )
        self._sizes = np.array([self._model.nq, self._model.nv, self._model.nu], dtype=np.int64)
        # What the post-step reads, gathered in one compiled call per step.
        fields = ("qpos", "qvel", "sensordata")
        self._gather_ptrs = np.array(
            [[getattr(sim.data, f).ctypes.data for f in fields] for sim in sims], dtype=np.int64
        )
        sizes = [getattr(s0.data, f).size for f in fields]
        self._gather_offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self._gathered = np.empty((self.num_envs, int(self._gather_offsets[-1])))
        self._last_time = np.zeros(self.num_envs)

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
        self._last_time[:] = 0.0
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
        clipped = np.clip(a, -1.0, 1.0)
        self._command[:] = first.action_map.to_physical(clipped)
        sim0 = first.sim
        if self._has_disturbance:
            for env in envs:
                env._apply_disturbances()
        self._saturated[:] = False
        inner_loop.run_substeps_batch(
            self._model._address, self._data_ptrs, self._field_ptrs, self._sizes,
            sim0.n_substeps, sim0._level_code, sim0.fidelity == "rigid_body", self._command,
            self._bias, sim0._params, sim0._mixer_inv, sim0._adr, self._observer,
            sim0.timestep, first.config.physics.gravity, self._saturated, self._gather_ptrs,
            self._gather_offsets, self._gathered,
        )
        obs, rewards, terminated, truncated, info = self._post_step(clipped)
        if self.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP:
            ended = terminated | truncated
            if ended.any():
                info["final_obs"], info["_final_obs"] = obs.copy(), ended
                for e in np.flatnonzero(ended):
                    obs[e] = self.envs[e].reset()[0]
                    self._last_time[e] = 0.0
            return obs, rewards, terminated, truncated, info
        obs, rewards, terminated, truncated = self._autoreset(obs, rewards, terminated,
                                                              truncated)
        return obs, rewards, terminated, truncated, info

    def _post_step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        envs, first = self.envs, self.envs[0]
        datas = self._datas
        time = np.array([d.time for d in datas])
        qpos, qvel, sensordata = (
            self._gathered[:, a:b]
            for a, b in zip(self._gather_offsets[:-1], self._gather_offsets[1:], strict=True)
        )
        layout = first.sim.layout
        state = layout.state(time, qpos, qvel, sensordata, None, None)
        ref = first.trajectory(time)
        if first.ideal_sensing:
            meas = state
        else:
            raw = layout.measurement(time, sensordata)
            noisy = [add_noise({k: v[e] for k, v in raw.items()}, first.scenario.measurement,
                               env.np_random) for e, env in enumerate(envs)]
            meas = {k: np.stack([m[k] for m in noisy]) for k in raw}
        q_meas, qd_meas = self._coordinates(meas)
        q_true = q_meas if first.ideal_sensing else self._coordinates(state)[0]
        obs = observation_vector(
            wrap_angles(ref.pos - q_meas, first.angle_mask), ref.vel - qd_meas, ref.acc, meas,
            first.fidelity == "rigid_body",
        )
        err = wrap_angles(ref.pos - q_true, first.angle_mask)
        pos_err = np.linalg.norm(err[:, :3], axis=1)
        angle_err = np.linalg.norm(err[:, first.angle_mask], axis=1)
        far = np.linalg.norm(state["load_pos"] - ref.pos[:, :3], axis=1) > MAX_TRACKING_ERROR_M
        # MuJoCo resets a copy whose accelerations blew up (time goes back to 0).
        diverged = (time < self._last_time) | ~np.isfinite(qpos).all(axis=1)
        contact = np.array([d.ncon > 0 and env.sim.contact_events().any
                            for d, env in zip(datas, envs, strict=True)])
        crashed = far | diverged | contact
        self._last_time = time
        terms = reward_terms(first.reward_weights, pos_err, angle_err, action, crashed,
                             first.truth.n)
        rewards = sum(terms.values())
        truncated = ~crashed & (time >= first.scenario.task.duration_s - 1e-9)
        info = {
            "time": time, "position_error_m": pos_err, "angle_error_rad": angle_err,
            "cable_tension": state["cable_tension"], "saturated": self._saturated.any(axis=1),
            **terms,
        }
        return obs, np.asarray(rewards, dtype=float), crashed, truncated, info

    def _coordinates(self, meas: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Batched coordinates; systems whose model does not broadcast go copy by copy."""
        first = self.envs[0]
        if first.coordinates_broadcast:
            return first.coordinates(meas)
        rows = [first.coordinates({k: v[e] for k, v in meas.items()})
                for e in range(self.num_envs)]
        return np.stack([r[0] for r in rows]), np.stack([r[1] for r in rows])

    def _autoreset(
        self, obs: np.ndarray, rewards: np.ndarray, terminated: np.ndarray,
        truncated: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        for e in np.flatnonzero(self._done):
            obs[e] = self.envs[e].reset()[0]
            self._last_time[e] = 0.0
            rewards[e], terminated[e], truncated[e] = 0.0, False, False
        self._done = terminated | truncated
        return obs, rewards, terminated, truncated

    def close_extras(self, **kwargs: Any) -> None:
        """Close every copy."""
        for env in self.envs:
            env.close()


def make_acts_vector_env(num_envs: int = 1, **kwargs: Any) -> CableTeamVectorEnv:
    """Vector entry point of ``multilift/ACTS-v0``."""
    from multilift.envs.acts_env import ACTSEnv

    return CableTeamVectorEnv(ACTSEnv, num_envs, **kwargs)


def make_flycrane_vector_env(num_envs: int = 1, **kwargs: Any) -> CableTeamVectorEnv:
    """Vector entry point of ``multilift/FlyCrane-v0``."""
    from multilift.envs.flycrane_env import FlyCraneEnv

    return CableTeamVectorEnv(FlyCraneEnv, num_envs, **kwargs)


__all__ = ["CableTeamVectorEnv", "make_acts_vector_env", "make_flycrane_vector_env"]
