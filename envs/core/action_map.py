"""Normalised [-1, 1] actions to physical commands, per action level, and back.

| level           | per quadrotor | physical = f(a), a in [-1, 1]                            |
|-----------------|---------------|----------------------------------------------------------|
| thrust_vector   | 3             | f_xy = f_bar a_xy, f_z = f_bar (a_z + 1) / 2  (N)        |
| acceleration    | 3             | u = a_max a  (m/s^2)                                     |
| velocity        | 3             | v* = v_max a  (m/s)                                      |
| rotor           | 4             | f_k = (f_bar / 4) (a_k + 1) / 2  (N)                     |

The onboard loops then clip to the thrust cone and rotor limits; both clippings are
reported as saturation.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from multilift.configs.schema import QuadrotorConfig

FloatArray = NDArray[np.float64]
ACTION_LEVELS = ("thrust_vector", "acceleration", "velocity", "rotor")


class ActionMap:
    """Affine map between normalised actions and physical commands of n quadrotors."""

    def __init__(self, level: str, quad: QuadrotorConfig, n: int) -> None:
        if level not in ACTION_LEVELS:
            raise ValueError(f"action_level={level!r} must be one of {ACTION_LEVELS}")
        self.level, self.n = level, n
        self.width = 4 if level == "rotor" else 3
        if level == "thrust_vector":
            scale = np.array([quad.max_thrust, quad.max_thrust, quad.max_thrust / 2])
            offset = np.array([0.0, 0.0, quad.max_thrust / 2])
        elif level == "acceleration":
            scale, offset = np.full(3, quad.max_acceleration), np.zeros(3)
        elif level == "velocity":
            scale, offset = np.full(3, quad.max_velocity), np.zeros(3)
        else:
            scale = offset = np.full(4, quad.max_thrust / 8)
        self.scale, self.offset = scale, offset

    @property
    def size(self) -> int:
        """Length of the flat normalised action."""
        return self.n * self.width

    def to_physical(self, action: FloatArray) -> FloatArray:
        """Flat normalised actions (..., n * width) to physical commands (..., n, width)."""
        a = np.asarray(action, dtype=float)
        return self.offset + self.scale * a.reshape(a.shape[:-1] + (self.n, self.width))

    def to_normalized(self, command: FloatArray) -> FloatArray:
        """Physical commands (..., n, width) to flat normalised actions, unclipped."""
        c = np.asarray(command, dtype=float)
        return ((c - self.offset) / self.scale).reshape(c.shape[:-2] + (-1,))
