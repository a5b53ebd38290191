"""Residual policies: action = baseline action + scale x policy action, at any level.

The baseline is a classical controller (``multilift.controllers``) that sees what a
robot measures (``measurement()``) and the reference; its physical command is mapped to
the env's normalised action, the policy's action is added with a ``scale``, and the sum
is clipped to [-1, 1]:

    a = clip(a_baseline + scale * a_policy, -1, 1)

With ``scale = 0`` the env flies exactly the baseline, bit for bit (tested). With
``policy_repeat = K`` the policy acts every K control periods while the baseline acts
every period (the policy's reward is the mean over the K periods): a slower, easier
credit assignment for corrections such as disturbance rejection.

:class:`ResidualWrapper` wraps one Gymnasium env; :class:`ResidualVectorEnv` wraps the
batched fast path, running the baseline once for all copies (the controllers take a
batch of measurements in one call).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

from multilift.controllers.base import Controller
from multilift.controllers.registry import get_controller_spec
from multilift.envs.core.vector_env import CableTeamVectorEnv
from multilift.envs.flight import state_row
from multilift.envs.models.reference import Reference


def make_baseline(controller: str | Controller, env: Any,
                  gains: Mapping[str, Any] | None = None) -> Controller:
    """The baseline ``controller`` (a registered name or an instance) for ``env``.

    A name is built on the env's nominal model with the scenario's gains for it,
    overridden by ``gains``.

    Raises:
        ValueError: if the controller's action level is not the env's.
    """
    u = env.unwrapped
    if isinstance(controller, str):
        spec = get_controller_spec(controller)
        merged = {**u.scenario.controller_gains.get(controller, {}), **(gains or {})}
        controller = spec.build(u.nominal_config(), merged or None)
    if controller.action_level != u.action_level:
        raise ValueError(f"the baseline outputs {controller.action_level!r} but the env's "
                         f"action_level is {u.action_level!r}")
    return controller


def baseline_action(controller: Controller, env: Any) -> np.ndarray:
    """The controller's normalised action (float32, clipped) for the env's measurement."""
    u = env.unwrapped
    command = controller.compute(u.measurement(), u.reference())
    return np.clip(u.action_map.to_normalized(command), -1.0, 1.0).astype(np.float32)


def residual_action(base: np.ndarray, policy: np.ndarray, scale: float) -> np.ndarray:
    """clip(base + scale * policy, -1, 1) as float32 (the env's action)."""
    total = base if scale == 0.0 else base + scale * np.asarray(policy, dtype=np.float32)
    return np.clip(total, -1.0, 1.0).astype(np.float32)


def _check_settings(scale: float, policy_repeat: int) -> None:
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not (
            0.0 <= scale <= 2.0):
        raise ValueError(f"residual scale={scale!r} must be a number in [0, 2]")
    if isinstance(policy_repeat, bool) or not isinstance(policy_repeat, int) or not (
            1 <= policy_repeat <= 1000):
        raise ValueError(f"residual policy_repeat={policy_repeat!r} must be an int in 1..1000")


class ResidualWrapper(gym.Wrapper):
    """A Gymnasium env flown by a baseline plus a learned correction.

    Args:
        env: A multilift env.
        controller: The baseline: a registered name (``backstepping``,
            ``robust-kinematic``) or a :class:`~multilift.controllers.base.Controller`.
        scale: Weight of the policy's action (0 flies the baseline alone).
        policy_repeat: Control periods per policy action (the baseline acts each one).
        gains: Gain overrides of a named controller.
    """

    def __init__(self, env: gym.Env, controller: str | Controller = "backstepping",
                 scale: float = 0.1, policy_repeat: int = 1,
                 gains: Mapping[str, Any] | None = None) -> None:
        super().__init__(env)
        _check_settings(scale, policy_repeat)
        self.controller = make_baseline(controller, env, gains)
        self.scale, self.policy_repeat = float(scale), policy_repeat
        #: Called as ``on_period(env, info)`` after every control period (recorders).
        self.on_period: Callable[[gym.Env, dict[str, Any]], None] | None = None

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Reset the env and the baseline."""
        self.controller.reset()
        return self.env.reset(seed=seed, options=options)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Run ``policy_repeat`` control periods of baseline + scale x ``action``."""
        total, periods = 0.0, 0
        for _ in range(self.policy_repeat):
            a = residual_action(baseline_action(self.controller, self.env), action, self.scale)
            obs, reward, terminated, truncated, info = self.env.step(a)
            if self.on_period is not None:
                self.on_period(self.env, info)
            total += float(reward)
            periods += 1
            if terminated or truncated:
                break
        info["baseline_action"] = a
        return obs, total / periods, terminated, truncated, info


class ResidualVectorEnv(VectorEnv):
    """The batched fast path flown by a baseline (run once for all copies) plus a policy.

    Same-step autoreset, as SB3 expects: a copy that ends during the ``policy_repeat``
    periods keeps its final observation in ``info["final_obs"]`` and goes on, reset, for
    the remaining periods of that step.

    Args:
        venv: A :class:`~multilift.envs.core.vector_env.CableTeamVectorEnv` in
            ``SAME_STEP`` autoreset mode.
        controller: As :class:`ResidualWrapper`.
        scale: As :class:`ResidualWrapper`.
        policy_repeat: As :class:`ResidualWrapper`.
        gains: As :class:`ResidualWrapper`.
    """

    def __init__(self, venv: CableTeamVectorEnv, controller: str | Controller = "backstepping",
                 scale: float = 0.1, policy_repeat: int = 1,
                 gains: Mapping[str, Any] | None = None) -> None:
        _check_settings(scale, policy_repeat)
        if venv.metadata["autoreset_mode"] != AutoresetMode.SAME_STEP:
            raise ValueError("ResidualVectorEnv needs a vector env in SAME_STEP autoreset mode")
        self.venv = venv
        self.controller = make_baseline(controller, venv.envs[0], gains)
        self.scale, self.policy_repeat = float(scale), policy_repeat
        self.num_envs = venv.num_envs
        self.metadata = venv.metadata
        self.single_action_space = venv.single_action_space
        self.single_observation_space = venv.single_observation_space
        self.action_space, self.observation_space = venv.action_space, venv.observation_space
        first = venv.envs[0]
        self._n, self._m = first.truth.n, first.truth.m
        self._action_map = first.action_map

    @property
    def envs(self) -> list[Any]:
        """The single copies."""
        return self.venv.envs

    def baseline_actions(self) -> np.ndarray:
        """The baseline's normalised actions (N, A), float32, for every copy's measurement."""
        kern = self.venv._kernel
        meas = state_row.split_row(kern.meas, self._n, self._m, state_row.MEASURED_KEYS)
        ref = Reference(kern.state[:, 0].copy(), kern.ref[:, 0].copy(), kern.ref[:, 1].copy(),
                        kern.ref[:, 2].copy())
        command = self.controller.compute(meas, ref)
        return np.clip(self._action_map.to_normalized(command), -1.0, 1.0).astype(np.float32)

    def reset(self, *, seed: int | list[int] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every copy and the baseline."""
        self.controller.reset()
        return self.venv.reset(seed=seed, options=options)

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                 np.ndarray, dict[str, Any]]:
        """``policy_repeat`` periods of baseline + scale x ``actions`` for every copy."""
        num = self.num_envs
        total, count = np.zeros(num), np.zeros(num)
        terminated, truncated = np.zeros(num, dtype=bool), np.zeros(num, dtype=bool)
        final_obs: np.ndarray | None = None
        reasons = np.full(num, None, dtype=object)
        for _ in range(self.policy_repeat):
            live = ~(terminated | truncated)
            a = residual_action(self.baseline_actions(), actions, self.scale)
            obs, reward, term, trunc, info = self.venv.step(a)
            total += np.where(live, reward, 0.0)
            count += live
            ended = live & (term | trunc)
            if ended.any():
                final_obs = obs.copy() if final_obs is None else final_obs
                final_obs[ended] = info["final_obs"][ended]
                reasons[ended] = info["termination"][ended]
                terminated |= ended & term
                truncated |= ended & trunc & ~term
            if not live.any():
                break
        out = {"termination": reasons}
        if final_obs is not None:
            out["final_obs"], out["_final_obs"] = final_obs, terminated | truncated
        return obs, total / np.maximum(count, 1), terminated, truncated, out

    def close_extras(self, **kwargs: Any) -> None:
        """Close the copies."""
        self.venv.close()
