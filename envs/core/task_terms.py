"""The task's terms: reward defaults and termination reasons.

The step kernel computes both per step; this module says what they are, so the env's
``info``, its docstring and the kernel agree. The observation's terms are its named
layout (:mod:`~multilift.envs.core.observation_layout`).
"""

from __future__ import annotations

from typing import Any

from multilift.envs.core import kernel_layout as kl

#: Reward weights (they sum to 1, so the reward lies in [0, 1] and is 0 only on a crash):
#: r = alive + position exp(-(e_p/w_p)^2) + position_coarse exp(-(e_p/w_pc)^2)
#:     + angle exp(-(e_C/w_C)^2) + angle_coarse exp(-(e_C/w_Cc)^2) + effort exp(-(|a|^2/n)/w_a)
#:     + capacity_margin (1 - exp(-max(gamma, 0)/w_gamma))  (off by default; needs
#:       ``compute_capacity_margin=True``).
#: The coarse kernels keep a gradient where the fine ones are flat (the load a few
#: decimetres off, the team's shape a few tenths of a radian off); both are off by default.
DEFAULT_REWARD_WEIGHTS = {"alive": 0.2, "position": 0.5, "position_coarse": 0.0, "angle": 0.2,
                          "effort": 0.1, "capacity_margin": 0.0, "angle_coarse": 0.0}
#: Kernel widths of the reward terms: load position error (m, fine and coarse), norm of the
#: coordinate-angle error (rad), mean squared normalised action per quadrotor, capacity
#: margin (N), coarse coordinate-angle error (rad).
DEFAULT_REWARD_WIDTHS = {"position_m": 0.05, "position_coarse_m": 0.3, "angle_rad": 0.1,
                         "effort": 0.5, "capacity_margin_n": 5.0, "angle_coarse_rad": 0.5}
#: Why an episode ended, from the kernel's flags (``info["termination"]``).
CRASH_REASONS = ((kl.S_DIVERGED, "diverged"), (kl.S_SLACK, "slack"),
                 (kl.S_QUAD_QUAD, "crash:quad_quad"), (kl.S_QUAD_GROUND, "crash:quad_ground"),
                 (kl.S_LOAD_GROUND, "crash:load_ground"), (kl.S_TOO_FAR, "tracking_error"))


def termination_reason(scalars: Any) -> str | None:
    """Why a step ended its episode, from one row of the kernel's ``scalars``.

    ``crash:<contact>``, ``diverged``, ``slack`` (analytic backend: a cable would go
    slack), ``tracking_error`` or ``time_limit``; ``None`` while
    the episode goes on.
    """
    if scalars[kl.S_CRASHED] > 0:
        for column, reason in CRASH_REASONS:
            if scalars[column] > 0:
                return reason
    return "time_limit" if scalars[kl.S_TRUNCATED] > 0 else None
