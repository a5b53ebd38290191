"""Normalised [-1, 1] actions to physical commands, per action level, and back.

A zero action is the trim: what holds the team still at its home configuration. Each
axis maps [-1, 0] linearly onto [low, trim] and [0, 1] onto [trim, high], so the range
stays inside the quadrotor's limits and the whole range is reachable:

| level         | per quadrotor | trim                            | range (per axis)          |
|---------------|---------------|---------------------------------|---------------------------|
| thrust_vector | 3 (N)         | static thrust f_i (cable share) | x, y +-f_bar; z f_min..f_bar |
| acceleration  | 3 (m/s^2)     | 0                               | +-a_max                   |
| velocity      | 3 (m/s)       | 0                               | +-v_max                   |
| velocity + yaw rate | 4 (m/s, rad/s) | 0                          | +-v_max, +-r_max          |
| rotor         | 4 (N)         | |f_i| / 4 each                  | f_min/4..f_bar/4          |

``action_scale`` (0 < s <= 1) shrinks the reachable range around the trim (a = 1 gives
trim + s (high - trim)): small exploration in physical units without touching the
policy's noise. The onboard loops then clip to the thrust cone and rotor limits; both
clippings are reported as saturation.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from multilift.configs.schema import QuadrotorConfig

FloatArray = NDArray[np.float64]
ACTION_LEVELS = ("thrust_vector", "acceleration", "velocity", "rotor")


class ActionMap:
    """Piecewise-linear map between normalised actions and physical commands of n quadrotors.

    Args:
        level: One of :data:`ACTION_LEVELS`.
        quad: The quadrotor description (limits).
        n: Team size.
        trim_thrust: Static thrust vectors (n, 3), N, that hold the home configuration;
            used by ``thrust_vector`` and ``rotor`` (``None``: each quadrotor's own weight).
        action_scale: Fraction of the range around the trim that a = +-1 reaches.
        yaw_rate_limit: At ``velocity``, adds a fourth number per quadrotor, the yaw-rate
            command in +-``yaw_rate_limit`` (rad/s) (bearing formations); ``None``: none.
    """

    def __init__(self, level: str, quad: QuadrotorConfig, n: int,
                 trim_thrust: FloatArray | None = None, action_scale: float = 1.0,
                 yaw_rate_limit: float | None = None) -> None:
        if level not in ACTION_LEVELS:
            raise ValueError(f"action_level={level!r} must be one of {ACTION_LEVELS}")
        if not (isinstance(action_scale, (int, float)) and not isinstance(action_scale, bool)
                and 0.0 < action_scale <= 1.0):
            raise ValueError(f"action_scale={action_scale!r} must be a number in (0, 1]")
        if yaw_rate_limit is not None and (level != "velocity" or not yaw_rate_limit > 0):
            raise ValueError(f"yaw_rate_limit={yaw_rate_limit!r} needs level='velocity' and a "
                             "positive rate (rad/s)")
        self.level, self.n = level, n
        self.width = 4 if level == "rotor" or yaw_rate_limit is not None else 3
        if trim_thrust is None:
            trim_thrust = np.tile([0.0, 0.0, quad.mass * 9.81], (n, 1))
        f = np.asarray(trim_thrust, dtype=float).reshape(n, 3)
        ones = np.ones((n, self.width))
        if level == "thrust_vector":
            trim = f.copy()
            low = ones * [-quad.max_thrust, -quad.max_thrust, quad.min_thrust]
            high = ones * quad.max_thrust
        elif level == "rotor":
            trim = np.repeat(np.linalg.norm(f, axis=1, keepdims=True) / 4.0, 4, axis=1)
            low, high = ones * quad.min_thrust / 4.0, ones * quad.max_thrust / 4.0
        else:
            bound = quad.max_acceleration if level == "acceleration" else quad.max_velocity
            bounds = [bound] * 3 + ([] if yaw_rate_limit is None else [yaw_rate_limit])
            trim, low, high = 0.0 * ones, -ones * bounds, ones * bounds
        trim = np.clip(trim, low, high)
        #: Command at a = 0 (n, width); gains of the positive and negative half-ranges.
        self.trim = trim
        self.gain_up = np.ascontiguousarray(action_scale * (high - trim))
        self.gain_down = np.ascontiguousarray(action_scale * (trim - low))

    @property
    def size(self) -> int:
        """Length of the flat normalised action."""
        return self.n * self.width

    def to_physical(self, action: FloatArray) -> FloatArray:
        """Flat normalised actions (..., n * width) to physical commands (..., n, width)."""
        a = np.asarray(action, dtype=float)
        a = a.reshape(a.shape[:-1] + (self.n, self.width))
        return self.trim + np.where(a >= 0.0, a * self.gain_up, a * self.gain_down)

    def to_normalized(self, command: FloatArray) -> FloatArray:
        """Physical commands (..., n, width) to flat normalised actions, unclipped."""
        d = np.asarray(command, dtype=float) - self.trim
        with np.errstate(divide="ignore", invalid="ignore"):
            a = np.where(d >= 0.0, d / self.gain_up, d / self.gain_down)
        a = np.where(np.isfinite(a), a, np.sign(d))  # a half-range of zero width
        return a.reshape(a.shape[:-2] + (-1,))
