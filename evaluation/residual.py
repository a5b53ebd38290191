"""Residual policies over a baseline named in the controllers' registry.

The wrappers of :mod:`multilift.envs.wrappers.residual` take a controller object (the
env layer never imports the controllers); here a name (``backstepping``,
``robust-kinematic``) becomes that object, built on the env's nominal model with the
scenario's gains for it. Training, evaluation and the CLI build residual envs this way,
from the ``residual`` section of a training config or run record (``controller``,
``scale``, ``policy_repeat``, ``gains``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from multilift.controllers.base import Controller
from multilift.controllers.registry import get_controller_spec
from multilift.envs.core.vector_env import CableTeamVectorEnv
from multilift.envs.wrappers.residual import ResidualVectorEnv, ResidualWrapper


def baseline_for(controller: str, env: Any, gains: Mapping[str, Any] | None = None
                 ) -> Controller:
    """The registered baseline ``controller`` built for ``env``.

    Args:
        controller: A registry name (``multilift list`` shows them).
        env: The env it flies (a single copy): its nominal model and its scenario's
            ``controller_gains`` for this name.
        gains: Gain overrides, over the scenario's.

    Raises:
        ValueError: for an unknown name (from the registry).
    """
    u = env.unwrapped
    spec = get_controller_spec(controller)
    merged = {**u.scenario.controller_gains.get(controller, {}), **(gains or {})}
    return spec.build(u.nominal_config(), merged or None)


def residual_env(env: Any, controller: str, scale: float = 0.1, policy_repeat: int = 1,
                 gains: Mapping[str, Any] | None = None) -> ResidualWrapper:
    """``env`` flown by the registered baseline ``controller`` plus ``scale`` x the policy.

    Arguments as :class:`~multilift.envs.wrappers.residual.ResidualWrapper`, with the
    baseline by name and its ``gains`` as :func:`baseline_for`.
    """
    return ResidualWrapper(env, baseline_for(controller, env, gains), scale, policy_repeat)


def residual_vector_env(venv: CableTeamVectorEnv, controller: str, scale: float = 0.1,
                        policy_repeat: int = 1, gains: Mapping[str, Any] | None = None
                        ) -> ResidualVectorEnv:
    """The batch ``venv`` flown by one baseline for all copies plus ``scale`` x the policy.

    Arguments as :func:`residual_env`; the baseline is built for the first copy (every
    copy has the same nominal model and scenario).
    """
    return ResidualVectorEnv(venv, baseline_for(controller, venv.envs[0], gains), scale,
                             policy_repeat)
