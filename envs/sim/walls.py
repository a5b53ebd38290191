"""Walls with a gap (:class:`~multilift.configs.schema.WallsConfig`): the scene's obstacle.

:func:`add_walls` puts two static boxes with contact on a body ``walls`` of the scene:
``walls/left`` (y below the gap) and ``walls/right`` (y above it). They collide with the
quadrotors' hulls and the load's (MuJoCo pushes back, and the episode flies on: a touch
is counted, not a crash). :class:`WallMonitor` reads, at the end of a control period:

- ``wall_contact``: a MuJoCo contact between a wall and a quadrotor's or the load's hull
  (the contact sensors ``walls/quad{i}``, ``walls/load``), or a cable crossing a wall.
  Cables are tendons, which MuJoCo does not collide, so a cable's contact is geometric:
  the segment from its quadrotor's centre to its anchor, against each wall's box;
- ``wall_clearance_m``: the smallest signed distance (m, negative when penetrating) from
  a wall to any hull (``mj_geomDistance``) or cable segment;
- ``load_past_walls``: the load's centre is beyond the walls' far face (seen from the
  side the team started on).
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from multilift.configs.schema import SystemConfig, WallsConfig

FloatArray = NDArray[np.float64]
#: Body and geom names of the walls.
WALLS_BODY = "walls"
WALL_GEOMS = ("walls/left", "walls/right")
#: Collision bits of the walls: they collide with the quadrotors' and the load's hulls.
_WALL_BITS = (1 | 2, 1 | 2)
#: Distances beyond this (m) are reported as this by ``mj_geomDistance``.
_DISTMAX_M = 100.0
#: Golden-section iterations of the cable-to-wall distance (tolerance 0.618^60 of a cable).
_SECTION_ITERATIONS = 60


def wall_boxes(walls: WallsConfig) -> list[tuple[FloatArray, FloatArray]]:
    """(centre, half-sizes) of each wall box (m), world frame, in :data:`WALL_GEOMS` order."""
    half_length = (walls.span - walls.gap_width) / 4.0
    offset = walls.gap_width / 2.0 + half_length
    half = np.array([walls.thickness / 2.0, half_length, walls.height / 2.0])
    return [(np.array([walls.position, walls.gap_center + sign * offset, walls.height / 2.0]),
             half) for sign in (-1.0, 1.0)]


def add_walls(spec: mujoco.MjSpec, walls: WallsConfig, hulls: list[str]) -> None:
    """Add the walls to ``spec`` and a contact sensor between them and each hull geom.

    Args:
        spec: The scene.
        walls: Where they stand.
        hulls: The geoms whose contacts with the walls count (quadrotors', load's);
            sensor ``walls/<body>`` for hull ``<body>/hull``.
    """
    body = spec.worldbody.add_body(name=WALLS_BODY)
    for name, (center, half) in zip(WALL_GEOMS, wall_boxes(walls), strict=True):
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, pos=list(center),
                      size=list(half), contype=_WALL_BITS[0], conaffinity=_WALL_BITS[1],
                      rgba=[0.6, 0.45, 0.35, 0.6])
    for hull in hulls:
        # intprm: data = found (bit 0), no reduction, at most one contact reported.
        spec.add_sensor(name=f"{WALLS_BODY}/{hull.split('/')[0]}",
                        type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=mujoco.mjtObj.mjOBJ_GEOM,
                        objname=hull, reftype=mujoco.mjtObj.mjOBJ_BODY, refname=WALLS_BODY,
                        intprm=[1, 0, 1])


def segment_box_distance(start: FloatArray, end: FloatArray, center: FloatArray,
                         half: FloatArray) -> FloatArray:
    """Smallest distance (m) from segments to an axis-aligned box, 0 where they cross it.

    The distance from a point to a box is convex along a segment, so a golden-section
    search over the segment's parameter finds its minimum.

    Args:
        start: Segment starts (k, 3), m.
        end: Segment ends (k, 3), m.
        center: Box centre (3,), m.
        half: Box half-sizes (3,), m.
    """
    def distance(s: FloatArray) -> FloatArray:
        point = start + s[:, None] * (end - start)
        outside = np.maximum(np.abs(point - center) - half, 0.0)
        return np.linalg.norm(outside, axis=1)

    ratio = (np.sqrt(5.0) - 1.0) / 2.0
    lo, hi = np.zeros(len(start)), np.ones(len(start))
    for _ in range(_SECTION_ITERATIONS):
        a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
        left = distance(a) <= distance(b)
        hi, lo = np.where(left, b, hi), np.where(left, lo, a)
    ends = np.minimum(distance(np.zeros(len(start))), distance(np.ones(len(start))))
    return np.minimum(distance((lo + hi) / 2.0), ends)


class WallMonitor:
    """Contacts and clearances between a cable team and its walls, read from MuJoCo.

    Args:
        model: The compiled scene (with :func:`add_walls`'s walls and sensors).
        cfg: Its system config (``cfg.walls`` set).
        hulls: The hull geoms given to :func:`add_walls`.
        start_x: The load's x at the start (m): the side the team flies from.
    """

    def __init__(self, model: mujoco.MjModel, cfg: SystemConfig, hulls: list[str],
                 start_x: float) -> None:
        assert cfg.walls is not None  # built only for a scene with walls
        self.walls = cfg.walls
        self._boxes = wall_boxes(cfg.walls)
        self._wall_ids = [model.geom(name).id for name in WALL_GEOMS]
        self._hull_ids = [model.geom(name).id for name in hulls]
        self._contact_adr = np.array([
            model.sensor_adr[model.sensor(f"{WALLS_BODY}/{h.split('/')[0]}").id]
            for h in hulls])
        self._quad_sites = np.array([model.site(f"quad{c.quadrotor}/com").id
                                     for c in cfg.cables], dtype=np.int64)
        self._anchor_sites = np.array([model.site(f"load/anchor{j}").id
                                       for j in range(len(cfg.cables))], dtype=np.int64)
        self._load_body = model.body("load").id
        self._side = 1.0 if start_x >= cfg.walls.position else -1.0

    def report(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, float | bool]:
        """``wall_contact``, ``wall_clearance_m`` and ``load_past_walls`` now (module doc)."""
        hull = min(mujoco.mj_geomDistance(model, data, h, w, _DISTMAX_M, None)
                   for h in self._hull_ids for w in self._wall_ids)
        start, end = data.site_xpos[self._quad_sites], data.site_xpos[self._anchor_sites]
        cable = min(float(np.min(segment_box_distance(start, end, center, half)))
                    for center, half in self._boxes)
        touching = bool(np.any(data.sensordata[self._contact_adr] > 0)) or cable <= 0.0
        beyond = self._side * (data.xpos[self._load_body, 0] - self.walls.position)
        return {"wall_contact": touching, "wall_clearance_m": float(min(hull, cable)),
                "load_past_walls": bool(beyond < -self.walls.thickness / 2.0)}
