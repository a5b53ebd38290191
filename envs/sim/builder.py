"""Build the MuJoCo scene of a cable system from its :class:`SystemConfig` (MjSpec).

One quadrotor description (:func:`add_quadrotor`) is instantiated n times; the load and
the m cables follow the config. Everything is named, and :class:`SceneNames` is the one
place those names are made:

- bodies ``quad{i}``, ``load``; sites ``quad{i}/com``, ``quad{i}/rotor{k}``,
  ``load/anchor{j}``;
- ``rigid_body`` fidelity: free joint ``quad{i}/root``, four thrust motors
  ``quad{i}/rotor{k}`` on the rotor sites with gear ``(0, 0, 1, 0, 0, -/+k_m)`` (thrust
  along the rotor axis plus its drag torque), optionally with first-order lag
  (``dyntype filter``);
- ``ideal_thrust`` fidelity: three slide joints ``quad{i}/x|y|z`` (attitude neglected)
  and three world-frame force actuators ``quad{i}/fx|fy|fz``;
- cables: spatial tendons ``cable{j}`` from ``quad{i}/com`` to ``load/anchor{j}`` with
  an upper length limit: the limit constraint pulls when the cable is stretched and
  never pushes, so a cable is taut or slack. Its tension is read from the sensor
  ``cable{j}/tension`` (``tendonlimitfrc``: the constraint force, N);
- measurement sensors ``meas/{body}/pos|quat|linvel|angvel`` that sample at the
  scenario's mocap rate with its latency, natively (MuJoCo sensor ``interval`` and
  ``delay``);
- crash sensors (MuJoCo ``contact`` sensors, the number of contacts found):
  ``crash/quad{i}/floor``, ``crash/quad{i}/quad{k}`` (i < k), ``crash/load/floor``.
- with ``cfg.walls``, two walls with a gap and their contact sensors
  (:mod:`~multilift.envs.sim.walls`).

Solver: ``implicitfast`` integrator, Newton solver. The cable limit uses
``solref = (physics.cable_timeconst, physics.cable_dampratio)`` and a stiff ``solimp``
so a taut cable stretches by well under a millimetre; the constraint force at rest
equals the statics' tension whatever the softness (the tests compare them).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from multilift.configs.schema import QuadrotorConfig, SystemConfig
from multilift.envs.flight.rotors import rotor_layout
from multilift.envs.sim.walls import add_walls

#: The fidelities with a MuJoCo scene (the env adds ``analytic``, which has none).
MUJOCO_FIDELITIES = ("rigid_body", "ideal_thrust")
_MEAS_KINDS = {
    "pos": mujoco.mjtSensor.mjSENS_FRAMEPOS,
    "quat": mujoco.mjtSensor.mjSENS_FRAMEQUAT,
    "linvel": mujoco.mjtSensor.mjSENS_FRAMELINVEL,
    "angvel": mujoco.mjtSensor.mjSENS_FRAMEANGVEL,
}
# Collision bits: quadrotors collide with each other, the floor and the load; the
# load with the floor and the quadrotors.
_QUAD_BITS = (1, 1 | 2)
_LOAD_BITS = (2, 1)
#: Lower length limit of a cable tendon (m); see :func:`build_spec`.
_CABLE_MIN_LENGTH = 1e-6


@dataclass(frozen=True)
class SceneNames:
    """Names of every element the simulation reads or writes.

    Attributes:
        n: Quadrotors.
        m: Cables.
        load: Body name of the carried load (``platform`` for the FPR).
    """

    n: int
    m: int
    load: str = "load"

    def quad(self, i: int) -> str:
        """Body name of quadrotor i."""
        return f"quad{i}"

    def rotor(self, i: int, k: int) -> str:
        """Site and actuator name of rotor k of quadrotor i."""
        return f"quad{i}/rotor{k}"

    def cable(self, j: int) -> str:
        """Tendon name of cable j."""
        return f"cable{j}"

    def tension(self, j: int) -> str:
        """Tension sensor of cable j."""
        return f"cable{j}/tension"

    def meas(self, body: str, kind: str) -> str:
        """Measurement sensor of ``kind`` (pos, quat, linvel, angvel) on ``body``."""
        return f"meas/{body}/{kind}"

    def onboard(self, i: int, kind: str) -> str:
        """Onboard sensor of quadrotor i on a ball joint (pos, quat, linvel, gyro)."""
        return f"onboard/{self.quad(i)}/{kind}"

    def bodies(self) -> list[str]:
        """Measured bodies: the quadrotors, then the load."""
        return [self.quad(i) for i in range(self.n)] + [self.load]

    def hulls(self) -> list[str]:
        """Collision geoms of the quadrotors, then the load's."""
        return [f"{self.quad(i)}/hull" for i in range(self.n)] + [f"{self.load}/hull"]

    def crash_pairs(self) -> list[tuple[str, str, str]]:
        """(sensor, geom, geom) of each crash contact.

        Every quadrotor with the floor, every pair of quadrotors, then the load with the floor.
        """
        hull = [f"{self.quad(i)}/hull" for i in range(self.n)]
        pairs = [(f"crash/{self.quad(i)}/floor", hull[i], "floor") for i in range(self.n)]
        pairs += [(f"crash/{self.quad(i)}/{self.quad(k)}", hull[i], hull[k])
                  for i in range(self.n) for k in range(i + 1, self.n)]
        return pairs + [(f"crash/{self.load}/floor", f"{self.load}/hull", "floor")]


def _add_meas_sensors(
    spec: mujoco.MjSpec, names: SceneNames, body: str, rate_hz: float | None, latency_s: float
) -> None:
    for kind, stype in _MEAS_KINDS.items():
        sensor = spec.add_sensor(
            name=names.meas(body, kind), type=stype, objtype=mujoco.mjtObj.mjOBJ_BODY,
            objname=body,
        )
        if rate_hz is not None:
            sensor.interval = [1.0 / rate_hz, 0.0]
        if latency_s > 0 or rate_hz is not None:
            sensor.delay = latency_s
            sensor.nsample = 2 + int(np.ceil(latency_s * spec.option.timestep ** -1)) + 2


def _set_inertial(body: mujoco.MjsBody, mass: float, inertia: tuple[float, ...]) -> None:
    """Give ``body`` an explicit inertial at its origin (geoms carry no mass)."""
    body.mass = mass
    body.inertia = list(inertia)
    body.ipos = [0.0, 0.0, 0.0]
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    body.explicitinertial = True


#: How a quadrotor is mounted: ``free`` (a free joint: rotors, ``rigid_body``), ``slide``
#: (three slide joints: a point mass, ``ideal_thrust``) or ``ball`` (a ball joint at its
#: centre on a parent body, the FPR's legs; either fidelity).
MOUNTS = ("free", "slide", "ball")
#: Onboard sensors of a ball-mounted quadrotor: world position, world orientation, world
#: linear velocity of its centre, body angular velocity (the state a free joint holds).
ONBOARD_KINDS = (("pos", mujoco.mjtSensor.mjSENS_FRAMEPOS, 3),
                 ("quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT, 4),
                 ("linvel", mujoco.mjtSensor.mjSENS_FRAMELINVEL, 3),
                 ("gyro", mujoco.mjtSensor.mjSENS_GYRO, 3))
#: Name of the world site that world-frame force actuators refer to (``refsite``).
WORLD_SITE = "world/frame"


def add_quadrotor(
    spec: mujoco.MjSpec,
    names: SceneNames,
    index: int,
    q: QuadrotorConfig,
    position: np.ndarray,
    fidelity: str,
    parent: mujoco.MjsBody | None = None,
    quat: np.ndarray | None = None,
) -> None:
    """Add quadrotor ``index`` at ``position`` (m) with its joints and actuators.

    Without ``parent`` it flies free in the world (``rigid_body``: free joint and rotors;
    ``ideal_thrust``: slide joints and world-frame force actuators). With ``parent`` it
    sits on a ball joint at its centre, at ``position`` and ``quat`` in the parent's frame
    (the FPR's leg ends): rotors for ``rigid_body``, world-frame force actuators at its
    centre for ``ideal_thrust`` (site transmission with the world ``refsite``), and the
    onboard sensors (:data:`ONBOARD_KINDS`) from which the onboard loops read its state.
    """
    name = names.quad(index)
    holder = spec.worldbody if parent is None else parent
    body = holder.add_body(name=name, pos=list(position))
    if quat is not None:
        body.quat = [float(c) for c in quat]
    _set_inertial(body, q.mass, q.inertia)
    body.add_site(name=f"{name}/com", size=[0.01, 0, 0])
    # Collision sphere (massless: the inertial above is explicit) and visuals.
    body.add_geom(
        name=f"{name}/hull", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[q.radius, 0, 0],
        contype=_QUAD_BITS[0], conaffinity=_QUAD_BITS[1], rgba=[0, 0, 0, 0], mass=0,
    )
    body.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.06, 0.06, 0.025], contype=0, conaffinity=0,
        rgba=[0.2, 0.2, 0.25, 1], mass=0,
    )
    pos, signs = rotor_layout(q)
    for k in range(4):
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, *pos[k]], size=[0.008, 0, 0],
            contype=0, conaffinity=0, rgba=[0.3, 0.3, 0.3, 1], mass=0,
        )
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CYLINDER, pos=list(pos[k] + [0, 0, 0.02]),
            size=[0.07, 0.004, 0], contype=0, conaffinity=0,
            rgba=[0.9, 0.4, 0.1, 0.6] if signs[k] < 0 else [0.1, 0.5, 0.9, 0.6], mass=0,
        )
    if parent is not None:
        body.add_joint(name=f"{name}/ball", type=mujoco.mjtJoint.mjJNT_BALL)
        for kind, stype, _ in ONBOARD_KINDS:
            gyro = stype == mujoco.mjtSensor.mjSENS_GYRO
            spec.add_sensor(name=names.onboard(index, kind), type=stype,
                            objtype=mujoco.mjtObj.mjOBJ_SITE if gyro else mujoco.mjtObj.mjOBJ_BODY,
                            objname=f"{name}/com" if gyro else name)
    elif fidelity == "rigid_body":
        body.add_freejoint(name=f"{name}/root")
    if fidelity == "rigid_body":
        for k in range(4):
            site = names.rotor(index, k)
            body.add_site(name=site, pos=list(pos[k]), size=[0.005, 0, 0])
            act = spec.add_actuator(name=site, target=site, trntype=mujoco.mjtTrn.mjTRN_SITE)
            act.gear = [0, 0, 1, 0, 0, signs[k] * q.drag_coefficient]
            act.ctrllimited = True
            act.ctrlrange = [q.min_thrust / 4.0, q.max_thrust / 4.0]
            if q.motor_time_constant > 0:
                act.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
                act.dynprm[0] = q.motor_time_constant
        return
    for axis, vec in zip("xyz", np.eye(3), strict=True):
        if parent is None:
            joint = body.add_joint(
                name=f"{name}/{axis}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=list(vec)
            )
            act = spec.add_actuator(
                name=f"{name}/f{axis}", target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT
            )
        else:  # a world-frame force at the centre (the refsite's frame)
            act = spec.add_actuator(name=f"{name}/f{axis}", target=f"{name}/com",
                                    trntype=mujoco.mjtTrn.mjTRN_SITE, refsite=WORLD_SITE)
            act.gear = [*vec, 0.0, 0.0, 0.0]
        act.ctrllimited = True
        act.ctrlrange = [-q.max_thrust, q.max_thrust] if axis != "z" else [0, q.max_thrust]


def add_measurement_sensors(spec: mujoco.MjSpec, names: SceneNames, rate_hz: float | None,
                            latency_s: float) -> None:
    """The mocap sensors of every measured body and the crash contact sensors."""
    for body in names.bodies():
        _add_meas_sensors(spec, names, body, rate_hz, latency_s)
    for name, geom1, geom2 in names.crash_pairs():
        # intprm: data = found (bit 0), no reduction, at most one contact reported.
        spec.add_sensor(
            name=name, type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=mujoco.mjtObj.mjOBJ_GEOM,
            objname=geom1, reftype=mujoco.mjtObj.mjOBJ_GEOM, refname=geom2, intprm=[1, 0, 1],
        )


def _add_load(spec: mujoco.MjSpec, cfg: SystemConfig, position: np.ndarray,
              quat: np.ndarray) -> None:
    load = cfg.load
    body = spec.worldbody.add_body(name="load", pos=list(position), quat=list(quat))
    _set_inertial(body, load.mass, load.inertia)
    body.add_freejoint(name="load/root")
    if load.type == "point_mass":
        body.add_geom(
            name="load/hull", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[load.radius, 0, 0],
            contype=_LOAD_BITS[0], conaffinity=_LOAD_BITS[1], rgba=[0.8, 0.7, 0.1, 1], mass=0,
        )
    else:
        body.add_geom(
            name="load/hull", type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[load.radius, load.radius, load.thickness],
            contype=_LOAD_BITS[0], conaffinity=_LOAD_BITS[1], rgba=[0.8, 0.7, 0.1, 1], mass=0,
        )
    for j, cable in enumerate(cfg.cables):
        body.add_site(name=f"load/anchor{j}", pos=list(cable.anchor), size=[0.01, 0, 0])


def new_spec(name: str, rate_hz: float, gravity: float) -> mujoco.MjSpec:
    """An empty scene with the settings every multilift scene shares.

    Args:
        name: Model name.
        rate_hz: Physics rate, Hz (the timestep is its inverse).
        gravity: Gravitational acceleration, m/s^2 (along -z).
    """
    spec = mujoco.MjSpec()
    spec.modelname = name
    spec.option.timestep = 1.0 / rate_hz
    spec.memory = 1 << 20  # 1 MiB arena: plenty for these scenes, and cache-friendly in batches
    spec.option.gravity = [0.0, 0.0, -gravity]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.visual.global_.offwidth = 640
    spec.visual.global_.offheight = 480
    return spec


def build_spec(
    cfg: SystemConfig,
    quad_positions: np.ndarray,
    load_position: np.ndarray,
    load_quat: np.ndarray,
    fidelity: str = "rigid_body",
    meas_rate_hz: float | None = None,
    meas_latency_s: float = 0.0,
) -> tuple[mujoco.MjSpec, SceneNames]:
    """Build the scene of ``cfg`` with the team at the given initial configuration.

    Args:
        cfg: The system config.
        quad_positions: Initial quadrotor positions (n, 3), m.
        load_position: Initial load position (3,), m.
        load_quat: Initial load orientation (4,), w x y z.
        fidelity: ``rigid_body`` or ``ideal_thrust``.
        meas_rate_hz: Sampling rate of the measurement sensors (mocap), Hz; ``None``
            samples every physics step.
        meas_latency_s: Latency of the measurement sensors, s.
    """
    if fidelity not in MUJOCO_FIDELITIES:
        raise ValueError(f"fidelity={fidelity!r} must be one of {MUJOCO_FIDELITIES}")
    names = SceneNames(cfg.n_quadrotors, cfg.m_cables)
    spec = new_spec(cfg.name, cfg.physics.rate_hz, cfg.physics.gravity)
    spec.stat.extent = 3.0
    spec.stat.center = list(load_position)
    world = spec.worldbody
    world.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20, 20, 0.1],
        rgba=[0.55, 0.6, 0.65, 1], contype=1 | 2, conaffinity=1 | 2,
    )
    world.add_light(pos=[0, 0, 6], dir=[0, 0, -1], diffuse=[0.8, 0.8, 0.8])
    camera = world.add_camera(
        name="track", pos=[4.0, -4.0, 3.5], xyaxes=[0.707, 0.707, 0, -0.35, 0.35, 0.87],
    )
    # Look at the load from a fixed position, wherever the team flies.
    camera.mode = mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODYCOM
    camera.targetbody = "load"
    for i in range(cfg.n_quadrotors):
        add_quadrotor(spec, names, i, cfg.quadrotor, quad_positions[i], fidelity)
    _add_load(spec, cfg, load_position, load_quat)
    for j, cable in enumerate(cfg.cables):
        tendon = spec.add_tendon(name=names.cable(j))
        tendon.limited = True
        # A lower bound of 1 um (never reached: the hulls collide first) keeps MuJoCo
        # from drawing near-taut cables as catenaries, whose solver returns NaN there
        # (mujoco 4.0.1: taut cables vanished from rendered frames). Physics unchanged.
        tendon.range = [_CABLE_MIN_LENGTH, cable.length]
        tendon.solref_limit = [cfg.physics.cable_timeconst, cfg.physics.cable_dampratio]
        tendon.solimp_limit = [0.99, 0.999, 0.001, 0.5, 2.0]
        tendon.width = 0.004
        tendon.rgba = [0.1, 0.1, 0.1, 1]
        tendon.wrap_site(f"quad{cable.quadrotor}/com")
        tendon.wrap_site(f"load/anchor{j}")
        spec.add_sensor(
            name=names.tension(j), type=mujoco.mjtSensor.mjSENS_TENDONLIMITFRC,
            objtype=mujoco.mjtObj.mjOBJ_TENDON, objname=names.cable(j),
        )
    add_measurement_sensors(spec, names, meas_rate_hz, meas_latency_s)
    if cfg.walls is not None:
        add_walls(spec, cfg.walls, names.hulls())
    return spec, names
