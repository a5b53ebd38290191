"""Per-episode draws of a scenario's disturbances and physical parameters.

Both come from the env's own seeded generator at ``reset``, so the same seed gives the
same episode. :func:`draw_disturbance` returns the episode's forces and onset (fixed ones
when the scenario does not randomise them); :func:`draw_physical` the scales of
``scenario.randomization``, which the env sets in its own MjModel.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from multilift.envs.core.scenario import DisturbanceConfig, RandomizationConfig

FloatArray = NDArray[np.float64]


class EpisodeDisturbance(NamedTuple):
    """One episode's disturbance (world frame).

    Attributes:
        start_time_s: Onset (s).
        low_level_force_n: Bias of every vehicle's commanded force (3,), N.
        quad_force_n: External force on every quadrotor (3,), N.
        load_force_n: External force on the load (3,), N.
        load_torque_n_m: External torque on a rigid load (3,), N m (fixed, never drawn).
    """

    start_time_s: float
    low_level_force_n: FloatArray
    quad_force_n: FloatArray
    load_force_n: FloatArray
    load_torque_n_m: FloatArray


class PhysicalDraw(NamedTuple):
    """One episode's physical parameters, as scales of the configured values."""

    payload_mass: float
    quad_mass: FloatArray
    thrust: float
    cable_length: float
    motor_time_constant: float
    noise: float


def draw_disturbance(dist: DisturbanceConfig, rng: np.random.Generator) -> EpisodeDisturbance:
    """The episode's disturbance, drawn where ``dist.random`` is set.

    Each force component is uniform in [-max, max] and the onset uniform in its window;
    without ``random`` the fixed values are returned and nothing is drawn.
    """
    rnd = dist.random
    if rnd is None:
        return EpisodeDisturbance(dist.start_time_s,
                                  np.asarray(dist.low_level_force_n, dtype=float),
                                  np.asarray(dist.quad_force_n, dtype=float),
                                  np.asarray(dist.load_force_n, dtype=float),
                                  np.asarray(dist.load_torque_n_m, dtype=float))
    start = float(rng.uniform(*rnd.start_time_s))
    low_level, quad, load = (rng.uniform(-bound, bound, 3) for bound in (
        rnd.low_level_force_max_n, rnd.quad_force_max_n, rnd.load_force_max_n))
    return EpisodeDisturbance(start, low_level, quad, load,
                              np.asarray(dist.load_torque_n_m, dtype=float))


def draw_physical(rnd: RandomizationConfig, rng: np.random.Generator,
                  n: int) -> PhysicalDraw:
    """The episode's scales, uniform in each range (one quadrotor-mass scale per vehicle)."""
    cable_length = float(rng.uniform(*rnd.cable_length_scale))
    return PhysicalDraw(
        payload_mass=float(rng.uniform(*rnd.payload_mass_scale)),
        quad_mass=rng.uniform(*rnd.quad_mass_scale, n),
        thrust=float(rng.uniform(*rnd.thrust_scale)), cable_length=cable_length,
        motor_time_constant=float(rng.uniform(*rnd.motor_time_constant_scale)),
        noise=float(rng.uniform(*rnd.noise_scale)))
