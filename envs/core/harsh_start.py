"""The harsh start of a recovery scenario (``task.harsh_start``), drawn per episode.

:func:`draw_harsh_start` takes the configuration of the reference's start (quadrotors on
taut cables, each in the trim of its static thrust) and draws, from the env's seeded
generator, the offset of the team, the quadrotors whose cables start slack, the tilt of
each quadrotor and the velocities, as :class:`~multilift.envs.core.scenario.HarshStartConfig`
documents. The start is consistent: no cable is longer than its length, a taut cable's
ends do not move apart or together, nothing touches the ground or another body;
:func:`start_contacts` says what a draw got wrong, and a wrong draw is drawn again.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from multilift.configs.schema import START_CLEARANCE_M, SystemConfig
from multilift.envs.core.scenario import HarshStartConfig
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.rotations import rotation_from_quaternion

FloatArray = NDArray[np.float64]

#: Draws tried before a harsh start is refused as impossible for the team.
MAX_DRAWS = 100


class HarshStart(NamedTuple):
    """One episode's harsh start (world frame, SI units).

    Attributes:
        quad_pos: Quadrotor positions (n, 3), m.
        load_pos: Load position (3,), m.
        quad_vel: Quadrotor velocities (n, 3), m/s.
        load_vel: Load velocity (3,), m/s.
        thrust: Each quadrotor's trim thrust (n, 3), N: its static share on taut cables,
            its weight where its cables are slack.
        tilt: Rotation of each quadrotor from its trim attitude (n, 3, 3).
        slack: Which quadrotors start with their cables slack (n,).
    """

    quad_pos: FloatArray
    load_pos: FloatArray
    quad_vel: FloatArray
    load_vel: FloatArray
    thrust: FloatArray
    tilt: FloatArray
    slack: NDArray[np.bool_]


def draw_harsh_start(harsh: HarshStartConfig, cfg: SystemConfig, quad_pos: FloatArray,
                     load_pos: FloatArray, load_rot: FloatArray, thrust: FloatArray,
                     rng: np.random.Generator) -> HarshStart:
    """Draw a consistent harsh start around a configuration on taut cables.

    Args:
        harsh: The distributions.
        cfg: The episode's system config (its cable lengths, bodies' radii, mass).
        quad_pos: Quadrotor positions (n, 3), m, every cable at its length.
        load_pos: Load position (3,), m.
        load_rot: Load attitude (3, 3).
        thrust: Each quadrotor's static (trim) thrust there (n, 3), N.
        rng: The env's generator.

    Raises:
        ValueError: if ``slack_quadrotors`` exceeds the team, or if no draw in
            :data:`MAX_DRAWS` is free of contact.
    """
    n = quad_pos.shape[0]
    if harsh.slack_quadrotors[1] > n:
        raise ValueError(f"task.harsh_start.slack_quadrotors={harsh.slack_quadrotors} "
                         f"asks for more slack quadrotors than the team's {n}")
    cables = CableSystemModel.from_config(cfg)
    for _ in range(MAX_DRAWS):
        start = _draw(harsh, cfg, cables, quad_pos, load_pos, load_rot, thrust, rng)
        found = start_contacts(cfg, start.quad_pos, start.load_pos, load_rot)
        if not found:
            return start
    raise ValueError(f"task.harsh_start: no start free of contact in {MAX_DRAWS} draws "
                     f"(last: {'; '.join(found)}); lower load_offset_max_m or "
                     "slack_shortening")


def start_contacts(cfg: SystemConfig, quad_pos: FloatArray, load_pos: FloatArray,
                   load_rot: FloatArray) -> list[str]:
    """What touches at a start: the ground clearance, hull overlaps, overlong cables.

    As :func:`multilift.configs.schema.check_start_geometry` asks of a home: quadrotors
    above ``quadrotor.radius`` + :data:`START_CLEARANCE_M`, centres at least two hull radii
    apart and a hull radius plus ``load.radius`` from the load's centre, the load's lowest
    point above the clearance, and no cable longer than its length.

    Returns:
        One line per violation (empty if the start is free).
    """
    radius, load = cfg.quadrotor.radius, cfg.load
    found = [f"quadrotor {i} at z = {p[2]:.3g} m" for i, p in enumerate(quad_pos)
             if p[2] <= radius + START_CLEARANCE_M]
    found += [f"quadrotors {i} and {j} touch" for i, j in itertools.combinations(range(len(
        quad_pos)), 2) if np.linalg.norm(quad_pos[i] - quad_pos[j]) < 2.0 * radius]
    found += [f"quadrotor {i} touches the load" for i, p in enumerate(quad_pos)
              if np.linalg.norm(p - load_pos) < radius + load.radius]
    half = ([load.radius] * 3 if load.type == "point_mass"
            else [load.radius, load.radius, load.thickness])
    if load_pos[2] - float(np.abs(load_rot[2]) @ np.asarray(half)) <= START_CLEARANCE_M:
        found.append(f"the load at z = {load_pos[2]:.3g} m")
    cables = CableSystemModel.from_config(cfg).cable_vectors(quad_pos, load_pos, load_rot)
    spans = np.linalg.norm(cables, axis=1)
    found += [f"cable {j} spans {s:.4g} m > its {c.length:.4g} m" for j, (c, s) in enumerate(
        zip(cfg.cables, spans, strict=True)) if s > c.length * (1.0 + 1e-9)]
    return found


def _draw(harsh: HarshStartConfig, cfg: SystemConfig, cables: CableSystemModel,
          quad_pos: FloatArray, load_pos: FloatArray, load_rot: FloatArray,
          thrust: FloatArray, rng: np.random.Generator) -> HarshStart:
    """One draw of the harsh start, in the order of :class:`HarshStartConfig`."""
    n = quad_pos.shape[0]
    offset = _ball_draw(rng, harsh.load_offset_max_m)
    quads, load = quad_pos + offset, load_pos + offset
    anchors = load + cables.anchor_offsets(load_rot)
    owner = cables.cable_quad
    slack = np.zeros(n, dtype=bool)
    slack[rng.permutation(n)[:rng.integers(harsh.slack_quadrotors[0],
                                           harsh.slack_quadrotors[1] + 1)]] = True
    trim = np.array(thrust, dtype=float)
    for i in np.flatnonzero(slack).tolist():
        centre = anchors[owner == i].mean(axis=0)
        # Every point between a quadrotor and the centroid of its anchors is nearer each
        # anchor than its cable's length (distance is convex): its cables go slack.
        quads[i] = centre + (1.0 - rng.uniform(*harsh.slack_shortening)) * (quads[i] - centre)
        trim[i] = [0.0, 0.0, cfg.quadrotor.mass * cfg.physics.gravity]
    tilt = np.stack([_tilt(rng, np.deg2rad(harsh.tilt_max_deg)) for _ in range(n)])
    vmax = harsh.speed_max_m_s
    load_vel = _ball_draw(rng, vmax)
    vectors = cables.cable_vectors(quads, load, load_rot)
    quad_vel = np.empty((n, 3))
    for i in range(n):
        rel = _ball_draw(rng, vmax)
        taut = vectors[(owner == i) & ~slack[i]]
        if taut.size:  # drop the components along the taut cables (least squares)
            rel -= taut.T @ np.linalg.lstsq(taut.T, rel, rcond=None)[0]
        quad_vel[i] = load_vel + _within_speed(load_vel, rel, vmax) * rel
    return HarshStart(quads, load, quad_vel, load_vel, trim, tilt, slack)


def _ball_draw(rng: np.random.Generator, radius: float) -> FloatArray:
    """A vector of uniform direction and length uniform in [0, radius]."""
    direction = rng.standard_normal(3)
    return direction / np.linalg.norm(direction) * rng.uniform(0.0, radius)


def _tilt(rng: np.random.Generator, max_angle: float) -> FloatArray:
    """A rotation by an angle uniform in [0, max_angle] (rad) about a uniform axis."""
    axis = rng.standard_normal(3)
    half = 0.5 * rng.uniform(0.0, max_angle)
    return rotation_from_quaternion(
        np.concatenate([[np.cos(half)], np.sin(half) * axis / np.linalg.norm(axis)]))


def _within_speed(base: FloatArray, extra: FloatArray, vmax: float) -> float:
    """The largest s in [0, 1] with |base + s extra| <= vmax (|base| <= vmax)."""
    if np.linalg.norm(base + extra) <= vmax:
        return 1.0
    a, b = float(extra @ extra), float(base @ extra)
    c = float(base @ base) - vmax * vmax
    return float(max(0.0, (-b + np.sqrt(max(b * b - a * c, 0.0))) / a))
