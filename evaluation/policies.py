"""One evaluation path for baselines and learned policies: ``predict(obs, ...)``.

Anything with stable-baselines3's ``predict(observation, state, episode_start,
deterministic) -> (action, state)`` can be evaluated. :class:`ControllerPolicy` gives a
classical controller that interface: it reads the env's measurement and reference (what
the real robot would have) and returns the normalised action.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from multilift.controllers.base import Controller


class Policy(Protocol):
    """The stable-baselines3 ``predict`` interface."""

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return the action for ``observation`` and the recurrent state."""
        ...


class ControllerPolicy:
    """Adapter: a :class:`Controller` flying an env, behind ``predict``.

    Args:
        controller: The baseline.
        env: The env it flies (its ``unwrapped`` gives measurement, reference and the
            action map).
    """

    def __init__(self, controller: Controller, env: Any) -> None:
        self.controller = controller
        self.env = env.unwrapped
        if self.env.action_level != controller.action_level:
            raise ValueError(
                f"controller outputs {controller.action_level!r} but the env's "
                f"action_level is {self.env.action_level!r}"
            )

    def reset(self) -> None:
        """Reset the controller before an episode."""
        self.controller.reset()

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Normalised action of the controller for the env's present measurement."""
        command = self.controller.compute(self.env.measurement(), self.env.reference())
        action = np.clip(self.env.action_map.to_normalized(command), -1.0, 1.0)
        return action.astype(np.float32), state


def load_sb3_policy(path: str) -> Policy:
    """Load a stable-baselines3 PPO/SAC/TD3 model saved at ``path`` (needs ``[train]``)."""
    try:
        from stable_baselines3 import PPO, SAC, TD3
    except ImportError as err:  # pragma: no cover - depends on the install
        raise RuntimeError(
            "--policy needs stable-baselines3: pip install multilift[train]"
        ) from err
    errors = []
    for algo in (PPO, SAC, TD3):
        try:
            return algo.load(path, device="cpu")
        except Exception as err:  # noqa: BLE001 - try the next algorithm
            errors.append(f"{algo.__name__}: {err}")
    raise ValueError(f"could not load a policy from {path}: " + "; ".join(errors))
