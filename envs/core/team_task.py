"""The task of a team env: observation layout, reward terms and termination.

In the spirit of dm_control's physics / task split, a :class:`TeamTask` is what the env
(:class:`~multilift.envs.core.base_env.TeamEnv`) observes, rewards and ends on; the
physics (:class:`~multilift.envs.core.physics.Physics`) is what it flies. The step kernel
computes the observation, the reward and the crash flags of every copy in one compiled
call, from the task's constants (its layout's scales and bounds, its weights and widths,
its tracking-error limit and duration); the task reads them back by name for ``info``.

Not to be confused with the scenario's ``task`` (the reference to follow:
:class:`~multilift.envs.core.scenario.ScenarioConfig`), which gives the duration and the
tracking-error limit here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from multilift.envs.core import kernel_layout as kl
from multilift.envs.core.arguments import check_weights
from multilift.envs.core.observation_layout import ObservationLayout
from multilift.envs.core.task_terms import (
    DEFAULT_REWARD_WEIGHTS,
    DEFAULT_REWARD_WIDTHS,
    termination_reason,
)

FloatArray = NDArray[np.float64]

#: The reward terms in ``info``, by the kernel's scalar column (the capacity margin's is
#: added where it is computed).
REWARD_COLUMNS = (("reward_alive", kl.S_REWARD_ALIVE), ("reward_position", kl.S_REWARD_POSITION),
                  ("reward_position_coarse", kl.S_REWARD_POSITION_COARSE),
                  ("reward_angle", kl.S_REWARD_ANGLE),
                  ("reward_angle_coarse", kl.S_REWARD_ANGLE_COARSE),
                  ("reward_effort", kl.S_REWARD_EFFORT))


@dataclass(frozen=True)
class TeamTask:
    """Observation layout, reward weights and widths, and termination limits of a team env.

    Attributes:
        layout: The observation's named entries (size, scale, bound, unit, owner).
        reward_weights: Weight of each reward term (:data:`DEFAULT_REWARD_WEIGHTS`'s keys).
        reward_widths: Kernel width of each term (:data:`DEFAULT_REWARD_WIDTHS`'s keys).
        max_tracking_error_m: Load distance from the reference that ends an episode, m.
        duration_s: Simulated time that truncates an episode, s.
        observe_capacity_margin: The observation holds the capacity-margin terms.
    """

    layout: ObservationLayout
    reward_weights: Mapping[str, float]
    reward_widths: Mapping[str, float]
    max_tracking_error_m: float
    duration_s: float
    observe_capacity_margin: bool = False

    @classmethod
    def from_arguments(cls, layout: ObservationLayout,
                       reward_weights: Mapping[str, float] | None,
                       reward_widths: Mapping[str, float] | None,
                       max_tracking_error_m: float, duration_s: float,
                       observe_capacity_margin: bool = False) -> TeamTask:
        """The task of the env's arguments, the weights and widths completed and checked.

        Raises:
            ValueError: An unknown or invalid weight or width, naming it.
        """
        return cls(layout,
                   check_weights(reward_weights, DEFAULT_REWARD_WEIGHTS, "reward_weights",
                                 allow_zero=True),
                   check_weights(reward_widths, DEFAULT_REWARD_WIDTHS, "reward_widths",
                                 allow_zero=False),
                   max_tracking_error_m, duration_s, observe_capacity_margin)

    def check_margin(self, compute_capacity_margin: bool, truth: Any) -> None:
        """Refuse margin observations or rewards without the margin or its compiled method.

        Args:
            compute_capacity_margin: The env computes the capacity margin.
            truth: The true model (``coupled``, ``m``, ``d``).

        Raises:
            ValueError: saying what is missing.
        """
        if not (self.observe_capacity_margin or self.reward_weights["capacity_margin"] > 0):
            return
        if not compute_capacity_margin:
            raise ValueError("observe_capacity_margin=True and reward_weights['capacity_margin']"
                             " > 0 need compute_capacity_margin=True")
        if truth.coupled and truth.m != truth.d:
            raise ValueError("the capacity margin of coupled tensions with m != d (support-"
                             "function method) is not compiled: it cannot be observed or "
                             "rewarded")

    def scaling(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Per-value scale of the observation and its bounds (low, high), after scaling."""
        return self.layout.scaling()

    def reward_terms(self, scalars: Any) -> dict[str, float]:
        """The reward's terms (``info["reward_*"]``) of one row of the kernel's scalars."""
        return {name: scalars[column] for name, column in REWARD_COLUMNS}

    def termination(self, scalars: Any) -> str | None:
        """Why a step ended its episode (``info["termination"]``), ``None`` while it goes on.

        See :func:`~multilift.envs.core.task_terms.termination_reason`.
        """
        return termination_reason(scalars)
