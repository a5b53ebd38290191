"""Reference trajectories over a coordinate vector: hover, trigonometric, quintic, waypoints.

Each returns a :class:`~multilift.envs.models.reference.Reference` (position, velocity,
acceleration) at time t. Built from a :class:`~multilift.envs.core.scenario.TaskConfig`
whose angles are in degrees; ``angle_mask`` says which coordinates are angles, and
they are converted to radians here, at the edge.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from multilift.envs.core.scenario import TaskConfig
from multilift.envs.models.reference import Reference, quintic_blend

FloatArray = NDArray[np.float64]


class Trajectory(Protocol):
    """Anything that samples a reference at a time.

    A trajectory may set ``constant = True`` (as :class:`Hover` does) when it never
    changes: an env then samples it once per episode.
    """

    def __call__(self, t: float | FloatArray) -> Reference:
        """The reference at time ``t`` (s), scalar or (N,) for N copies."""
        ...


class Hover:
    """Hold a constant configuration."""

    constant = True

    def __init__(self, center: FloatArray) -> None:
        self.center = np.asarray(center, dtype=float)
        self._zero = np.zeros_like(self.center)

    def __call__(self, t: float | FloatArray) -> Reference:
        """The reference at time ``t`` (s), scalar or (N,) for N copies."""
        shape = np.shape(t) + self.center.shape
        pos = np.broadcast_to(self.center, shape).copy()
        return Reference(t, pos, np.zeros(shape), np.zeros(shape))


class Trigonometric:
    """x(t) = c + r(t) a sin(2 pi f t + phase), per coordinate.

    The ramp r(t) is the quintic blend of t / ``ramp_time`` (1 without a ramp): with
    one, the reference starts at rest at c and its velocity and acceleration stay
    continuous, (r s)' = r' s + r s' and (r s)'' = r'' s + 2 r' s' + r s''.
    """

    def __init__(
        self, center: FloatArray, amplitude: FloatArray, frequency_hz: FloatArray,
        phase: FloatArray, ramp_time: float = 0.0,
    ) -> None:
        self.center = np.asarray(center, dtype=float)
        self.amplitude = np.asarray(amplitude, dtype=float)
        self.omega = 2 * np.pi * np.asarray(frequency_hz, dtype=float)
        self.phase = np.asarray(phase, dtype=float)
        self.ramp_time = float(ramp_time)

    def __call__(self, t: float | FloatArray) -> Reference:
        """The reference at time ``t`` (s), scalar or (N,) for N copies."""
        arg = np.multiply.outer(t, self.omega) + self.phase
        s, c = np.sin(arg), np.cos(arg)
        pos = self.amplitude * s
        vel = self.amplitude * self.omega * c
        acc = -self.amplitude * self.omega**2 * s
        if self.ramp_time > 0:
            r, r_dot, r_ddot = (np.asarray(x)[..., None] for x in quintic_blend(
                np.asarray(t, dtype=float) / self.ramp_time))
            r_dot, r_ddot = r_dot / self.ramp_time, r_ddot / self.ramp_time**2
            pos, vel, acc = (r * pos, r_dot * pos + r * vel,
                             r_ddot * pos + 2 * r_dot * vel + r * acc)
        return Reference(t, self.center + pos, vel, acc)


class Waypoints:
    """Rest-to-rest quintic legs through successive goals, each of ``move_time`` s."""

    def __init__(
        self, start: FloatArray, goals: list[FloatArray], move_time: float, start_time: float
    ) -> None:
        self.points = [np.asarray(start, dtype=float)] + [np.asarray(g, float) for g in goals]
        self.move_time = move_time
        self.start_time = start_time

    def __call__(self, t: float | FloatArray) -> Reference:
        """The reference at time ``t`` (s), scalar or (N,) for N copies."""
        points = np.stack(self.points)
        tau = np.asarray(t, dtype=float) - self.start_time
        leg = np.clip(np.floor(tau / self.move_time), 0, len(self.points) - 2).astype(int)
        phase = (tau - leg * self.move_time) / self.move_time
        blend_pos, blend_vel, blend_acc = quintic_blend(phase)
        moving = (tau >= 0) & (tau - leg * self.move_time <= self.move_time)
        s_pos = np.where(tau < 0, 0.0, blend_pos)
        s_vel = np.where(moving, blend_vel, 0.0)
        s_acc = np.where(moving, blend_acc, 0.0)
        a, delta = points[leg], points[leg + 1] - points[leg]
        return Reference(
            t, a + delta * s_pos[..., None], delta * s_vel[..., None] / self.move_time,
            delta * s_acc[..., None] / self.move_time**2,
        )


def _vector(values: tuple[float, ...] | None, default: FloatArray, angle_mask: FloatArray,
            name: str) -> FloatArray:
    if values is None:
        return default.copy()
    arr = np.asarray(values, dtype=float)
    if arr.shape != default.shape:
        raise ValueError(f"task.{name} needs {default.size} values, got {arr.size}")
    return np.where(angle_mask, np.deg2rad(arr), arr)


def make_trajectory(task: TaskConfig, home: FloatArray, angle_mask: NDArray[np.bool_]
                    ) -> Trajectory:
    """Build the trajectory of ``task`` around the system's ``home`` coordinates (SI)."""
    mask = np.asarray(angle_mask, dtype=bool)
    center = _vector(task.center, home, mask, "center")
    if task.kind == "hover":
        return Hover(center)
    if task.kind == "trigonometric":
        zeros = np.zeros_like(home)
        return Trigonometric(
            center,
            _vector(task.amplitude, zeros, mask, "amplitude"),
            np.asarray(_vector(task.frequency_hz, zeros, np.zeros_like(mask), "frequency_hz")),
            np.deg2rad(np.asarray(task.phase_deg)) if task.phase_deg is not None else zeros,
            task.ramp_time_s,
        )
    goals = [task.goal] if task.kind == "quintic" else list(task.waypoints or [])
    return Waypoints(
        center, [_vector(g, home, mask, "goal") for g in goals], task.move_time_s,
        task.start_time_s,
    )
