"""Residual policies: action = baseline action + scale x policy action, at any level.

The baseline is a controller object (:class:`BaselineController`: a
:class:`multilift.controllers.base.Controller` is one) that sees what a robot measures
(``measurement()``) and the reference; its physical command is mapped to the env's
normalised action, the policy's action is added with a ``scale``, and the sum is clipped
to [-1, 1]:

    a = clip(a_baseline + scale * a_policy, -1, 1)

With ``scale = 0`` the env flies exactly the baseline, bit for bit (tested). With
``policy_repeat = K`` the policy acts every K control periods while the baseline acts
every period (the policy's reward is the mean over the K periods): a slower, easier
credit assignment for corrections such as disturbance rejection.

:class:`ResidualWrapper` wraps one Gymnasium env; :class:`ResidualVectorEnv` wraps the
batched fast path, running the baseline once for all copies (the controllers take a
batch of measurements in one call). A baseline named in the controllers' registry is
built above this layer (:mod:`multilift.evaluation.residual`), never here.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from numpy.typing import NDArray

from multilift.envs.core.vector_env import CableTeamVectorEnv
from multilift.envs.flight import state_row
from multilift.envs.models.reference import Reference


@runtime_checkable
class BaselineController(Protocol):
    """What the residual wrappers call on their baseline.

    Attributes:
        action_level: The env action level of its command (``thrust_vector``,
            ``acceleration``, ``velocity``): it must be the env's.
    """

    action_level: str

    def reset(self) -> None:
        """Forget any internal state before an episode."""
        ...

    def compute(self, measurement: Mapping[str, NDArray[np.float64]],
                reference: Reference) -> NDArray[np.float64]:
        """The physical command (n, 3) for a measurement (SI, world frame) and reference.

        Batched: measured arrays (N, ...) and reference rows (N, k) give (N, n, 3).
        """
        ...


def check_baseline(controller: Any, env: Any) -> BaselineController:
    """``controller``, checked to be a controller object at the env's action level.

    Raises:
        TypeError: if it is not one (a registry name is built by
            :func:`multilift.evaluation.residual.baseline_for`).
        ValueError: if the controller's action level is not the env's.
    """
    if not isinstance(controller, BaselineController):
        raise TypeError(f"controller must be a controller object with action_level, reset() "
                        f"and compute(), got {controller!r}; build a registered baseline with "
                        f"multilift.evaluation.residual.baseline_for(name, env)")
    level = env.unwrapped.action_level
    if controller.action_level != level:
        raise ValueError(f"the baseline outputs {controller.action_level!r} but the env's "
                         f"action_level is {level!r}")
    return controller


def baseline_action(controller: BaselineController, env: Any) -> np.ndarray:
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
        controller: The baseline, at the env's action level (a
            :class:`~multilift.controllers.base.Controller`).
        scale: Weight of the policy's action (0 flies the baseline alone).
        policy_repeat: Control periods per policy action (the baseline acts each one).

    Raises:
        TypeError: if ``controller`` is not a controller object.
        ValueError: for a scale outside [0, 2], a policy_repeat outside 1..1000, or a
            controller at another action level.
    """

    def __init__(self, env: gym.Env, controller: BaselineController, scale: float = 0.1,
                 policy_repeat: int = 1) -> None:
        super().__init__(env)
        _check_settings(scale, policy_repeat)
        self.controller = check_baseline(controller, env)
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

    Raises:
        TypeError: As :class:`ResidualWrapper`.
        ValueError: As :class:`ResidualWrapper`, and for a venv not in ``SAME_STEP`` mode.
    """

    def __init__(self, venv: CableTeamVectorEnv, controller: BaselineController,
                 scale: float = 0.1, policy_repeat: int = 1) -> None:
        _check_settings(scale, policy_repeat)
        if venv.metadata["autoreset_mode"] != AutoresetMode.SAME_STEP:
            raise ValueError("ResidualVectorEnv needs a vector env in SAME_STEP autoreset mode")
        self.venv = venv
        self.controller = check_baseline(controller, venv.envs[0])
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
