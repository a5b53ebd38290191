"""Batched fast path: N copies of a system env stepped together in compiled threads.

``gymnasium.make_vec("multilift/ACTS-v1", num_envs=64,
vectorization_mode="vector_entry_point")`` returns a :class:`CableTeamVectorEnv`. Each
copy keeps its own :class:`~multilift.envs.core.base_env.TeamEnv` (its MjData, seed,
scenario state), but a step does no Python per copy for the physics: the whole step of
every copy (action map, onboard loops, ``mj_step``, state, coordinates, observation,
errors, reward terms) runs in one numba ``prange`` over their MjData, each copy in one
thread, through the same compiled per-copy code as a single env
(:class:`~multilift.envs.core.step_kernel.StepKernel`), so the physics and the observations
equal those of N single envs bit for bit (tested).

Autoreset follows Gymnasium's ``NEXT_STEP`` mode by default: the step after a copy ended
resets it (its action is ignored, its physics not stepped) and returns its first
observation, with reward 0 and an ``info`` row that describes the new episode's start
(``time`` 0, ``termination`` ``None``); the ended episode's last ``info`` is the one of the
step that ended it. With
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
from multilift.envs.core.base_env import TeamEnv
from multilift.envs.core.heap import release_free_heap
from multilift.envs.core.team_task import REWARD_COLUMNS
from multilift.envs.core.termination import termination_code

_AUTORESET_MODES = {"nextstep": AutoresetMode.NEXT_STEP, "samestep": AutoresetMode.SAME_STEP}


def parse_autoreset_mode(mode: AutoresetMode | str) -> AutoresetMode:
    """Gymnasium's autoreset mode from its enum or any spelling of its name.

    ``AutoresetMode.NEXT_STEP``, ``"NEXT_STEP"``, ``"next_step"`` and ``"NextStep"`` (the
    enum's value) all name the same mode; ``DISABLED`` is refused (the batch always resets).
    """
    key = mode.value if isinstance(mode, AutoresetMode) else str(mode)
    parsed = _AUTORESET_MODES.get(key.replace("_", "").lower())
    if parsed is None:
        raise ValueError(f"autoreset_mode={mode!r} must be NEXT_STEP or SAME_STEP (the "
                         "AutoresetMode enum, or its name in any case, e.g. 'same_step')")
    return parsed


def copy_seeds(copies: np.ndarray, seed: int | list[int] | None,
               num_envs: int) -> tuple[np.ndarray, list[int | None]]:
    """The rows and seeds of a partial reset (``reset_copies``) of a batch of ``num_envs``.

    Copy i gets ``seed + i`` (its index in the batch); a list gives one seed per entry of
    ``copies``; ``None`` continues each copy's own generator.

    Raises:
        ValueError: a copy outside ``[0, num_envs)``, or a seed list of another length.
    """
    rows = np.asarray(copies, dtype=np.int64).reshape(-1)
    if rows.size and (rows.min() < 0 or rows.max() >= num_envs):
        raise ValueError(f"copies {rows.tolist()} must lie in [0, {num_envs})")
    if isinstance(seed, list) and len(seed) != rows.size:
        raise ValueError(f"seed list of length {len(seed)} must give one seed per copy "
                         f"({rows.size})")
    seeds: list[int | None] = (list(seed) if isinstance(seed, list) else
                               [None if seed is None else seed + int(e) for e in rows])
    return rows, seeds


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
        env_cls: type[TeamEnv],
        num_envs: int,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **env_kwargs: Any,
    ) -> None:
        if (isinstance(num_envs, (bool, np.bool_)) or not isinstance(num_envs, (int, np.integer))
                or num_envs < 1):
            raise ValueError(f"num_envs={num_envs!r} must be an int >= 1")
        mode = parse_autoreset_mode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        env_kwargs.pop("render_mode", None)
        env_kwargs.setdefault("compute_capacity_margin", False)
        first = env_cls(**env_kwargs)
        # The copies take the first one's resolved config and scenario (no file read each).
        copy_kwargs = {**env_kwargs, "config": first.copy_config(), "scenario": first.scenario}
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
        return self.reset_copies(np.arange(self.num_envs), seed=seed, options=options), {}

    def reset_copies(
        self, copies: np.ndarray, *, seed: int | list[int] | None = None,
        options: dict[str, Any] | None = None,
    ) -> np.ndarray:
        """Reset only copies ``copies`` (the others keep their episodes); their observations.

        For libraries that reset the copies they saw end (TorchRL's ``_reset`` mask): a
        reset copy steps normally at the next :meth:`step`, not reset again by the autoreset.

        Args:
            copies: Indices of the copies to reset (int array, each in ``[0, num_envs)``).
            seed: Copy i gets ``seed + i`` (its index in the batch); a list gives one seed per
                entry of ``copies``; ``None`` continues each copy's own generator.
            options: As a single env's ``reset``.

        Returns:
            Their first observations, shape ``(len(copies), obs_dim)``.
        """
        rows, seeds = copy_seeds(copies, seed, self.num_envs)
        obs = np.zeros((rows.size, *self.envs[0].observation_space.shape), dtype=np.float32)
        for r, (e, s) in enumerate(zip(rows.tolist(), seeds, strict=True)):
            obs[r] = self.envs[e].reset(seed=s, options=options)[0]
        self._done[rows] = False
        return obs

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every copy one control period (copies that ended last step reset)."""
        first = self.envs[0]
        a = np.asarray(actions, dtype=float)
        if a.shape != (self.num_envs, first.action_map.size):
            raise ValueError(
                f"actions shape {a.shape} must be ({self.num_envs}, {first.action_map.size})"
            )
        if not np.all(np.isfinite(a)):
            raise ValueError("actions contain NaN or inf; allowed range is [-1, 1]")
        kern = self._kernel
        kern.actions[:] = a
        # NEXT_STEP: the copies that ended last step reset instead of stepping.
        resetting = self._done.copy()
        live = np.flatnonzero(~resetting)
        self._prepare_period(live)
        rows = kern.all_rows if live.size == self.num_envs else live
        if rows.size and kern.run(rows) == kl.STATUS_SINGULAR:
            bad = [int(e) for e in rows if kern.status[e] == kl.STATUS_SINGULAR]
            raise ValueError(f"copies {bad}: the measured state has no coordinates (singular "
                             "kinematic Jacobian)")
        if self.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP:
            obs, rewards, terminated, truncated, info = self._post_step()
            ended = terminated | truncated
            if ended.any():
                info["final_obs"], info["_final_obs"] = obs.copy(), ended
                for e in np.flatnonzero(ended):
                    obs[e] = self.envs[e].reset()[0]
            return obs, rewards, terminated, truncated, info
        for e in np.flatnonzero(resetting):  # re-senses the copy's kernel row
            self.envs[e].reset()
        # Every row of info now describes the step's observation: a reset row its new
        # episode's start (as a single env's reset info), not the dead episode.
        obs, rewards, terminated, truncated, info = self._post_step()
        rewards[resetting], terminated[resetting], truncated[resetting] = 0.0, False, False
        info["termination"][resetting] = None
        info["termination_code"][resetting] = 0
        self._done = terminated | truncated
        return obs, rewards, terminated, truncated, info

    def _prepare_period(self, live: np.ndarray) -> None:
        """The period's disturbances, faults, reference and noise draws of copies ``live``."""
        envs, first, kern = self.envs, self.envs[0], self._kernel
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
            for e in live:
                envs[e].draw_noise(kern.noise[e])

    def _post_step(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        kern = self._kernel
        sc = kern.scalars
        info = {
            "time": kern.state[:, 0].copy(), "position_error_m": sc[:, kl.S_POSITION_ERROR].copy(),
            "angle_error_rad": sc[:, kl.S_ANGLE_ERROR].copy(),
            "cable_tension": kern.state[:, self.envs[0].tension_slice].copy(),
            "saturated": (sc[:, kl.S_SATURATED] > 0) | (sc[:, kl.S_ACTION_CLIPPED] > 0),
            **{name: sc[:, column].copy() for name, column in REWARD_COLUMNS},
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
            reasons[e] = self.envs[e].task.termination(sc[e])
        info["termination"] = reasons
        info["termination_code"] = np.array([termination_code(r) for r in reasons],
                                            dtype=np.int64)
        return kern.obs.copy(), sc[:, kl.S_REWARD].copy(), terminated, truncated, info

    def close_extras(self, **kwargs: Any) -> None:
        """Close every copy and give the C heap's free memory back.

        The trim returns what batches closed and dropped before left freed
        (:mod:`~multilift.envs.core.heap`), so a loop that builds and closes batches stays
        near one batch's size.
        """
        for env in self.envs:
            env.close()
        release_free_heap()


__all__ = ["CableTeamVectorEnv"]
