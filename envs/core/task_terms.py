"""The task's terms: reward defaults, observation scaling and bounds, termination reasons.

The step kernel computes all three per step; this module says what they are, so the
env's spaces, its docstring and the kernel agree.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from multilift.envs.core import kernel_layout as kl
from multilift.envs.core import step_kernel as sk

FloatArray = NDArray[np.float64]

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
#: Observation scale of position errors (1/m): 10 maps 10 cm to 1.
POSITION_ERROR_SCALE = 10.0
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


def observation_scaling(angle_mask: NDArray[np.bool_], config: Any, fidelity: str,
                        max_error: float, integral: bool = False,
                        capacity_margin: bool = False, reach: float | None = None,
                        ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Per-entry scale of the observation and its bounds (low, high), after scaling.

    Position errors are scaled by :data:`POSITION_ERROR_SCALE` and bounded by the
    termination distance ``max_error`` (m; twice, for measurement noise), angle errors
    (rad) by pi, quadrotor positions relative to the load by the longest cable plus
    anchor radius (bounded by 1.5: taut cables stretch a little), thrust axes (rigid
    bodies and analytic quadrotors, :func:`~multilift.envs.core.step_kernel.has_thrust_axes`)
    by 1; rates and the reference acceleration are in SI units, unbounded. With
    ``integral`` the low-passed position error follows; with ``capacity_margin`` gamma
    and the cable tensions over f_bar. ``reach`` (m) replaces the cables' reach (the FPR:
    platform radius plus leg length).
    """
    k, n = angle_mask.size, config.n_quadrotors
    if reach is None:
        reach = max(c.length + float(np.linalg.norm(c.anchor)) for c in config.cables)
    pos_bound = 2.0 * max_error * POSITION_ERROR_SCALE
    err_scale = np.where(angle_mask, 1.0, POSITION_ERROR_SCALE)
    err_bound = np.where(angle_mask, np.pi, pos_bound)
    inf_k, inf_n = np.full(k, np.inf), np.full(3 * n, np.inf)
    scale = [err_scale, np.ones(2 * k), np.full(3 * n, 1.0 / reach), np.ones(3 * n + 3)]
    bound = [err_bound, inf_k, inf_k, np.full(3 * n, 1.5), inf_n, np.full(3, np.inf)]
    if sk.has_thrust_axes(fidelity):
        scale.append(np.ones(3 * n))
        bound.append(np.ones(3 * n))
    if integral:
        scale.append(np.full(3, POSITION_ERROR_SCALE))
        bound.append(np.full(3, pos_bound))
    if capacity_margin:  # gamma and the m cable tensions, over f_bar
        f_bar = float(config.quadrotor.max_thrust)
        scale.append(np.full(len(config.cables) + 1, 1.0 / f_bar))
        bound.append(np.concatenate([[float(n)], np.full(len(config.cables), np.inf)]))
    high = np.concatenate(bound)
    return np.concatenate(scale), -high, high
