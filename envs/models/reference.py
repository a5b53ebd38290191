"""A reference sample: desired coordinates and their first two time derivatives."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class Reference:
    """Desired value of a system's controlled coordinates at one instant.

    The coordinates are the ones the system's controller uses (ACTS: X = [x_p, C] with
    cable angles in radians; Fly-Crane: q = [p_L, eta_L, alpha]).

    A batch of N samples (one per copy) has ``time`` (N,) and rows (N, k).

    Attributes:
        time: Time of the sample (s), or (N,).
        pos: Desired coordinates (k,) or (N, k).
        vel: Their first derivative (k,) or (N, k).
        acc: Their second derivative (k,) or (N, k).
    """

    time: float | NDArray[np.float64]
    pos: NDArray[np.float64]
    vel: NDArray[np.float64]
    acc: NDArray[np.float64]


def quintic_blend(s: float | NDArray[np.float64]) -> tuple[Any, Any, Any]:
    """Rest-to-rest quintic 10 s^3 - 15 s^4 + 6 s^5 and its two derivatives, s in [0, 1].

    ``s`` is clipped to [0, 1]; scalar or array.
    """
    s = np.clip(s, 0.0, 1.0)
    return (
        10 * s**3 - 15 * s**4 + 6 * s**5,
        30 * s**2 - 60 * s**3 + 30 * s**4,
        60 * s - 180 * s**2 + 120 * s**3,
    )
