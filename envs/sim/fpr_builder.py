"""Build the Flying Parallel Robot as a MuJoCo kinematic tree from its :class:`FprConfig`.

The tree (no loop constraints, so it is exact):

- body ``platform`` on the free joint ``platform/root`` (qpos: position, quaternion;
  qvel: linear velocity in the world frame, angular velocity in the platform frame, the
  order of nu in :mod:`multilift.envs.models.fpr`), its centre of mass at its origin,
  collision disc ``platform/hull``; site ``platform/ee`` (the end effector: the tip of the
  tool under the platform's centre), the tip's ball ``platform/tool`` and a ``touch``
  sensor ``platform/tool/force`` (the normal contact force on the tip, N);
- bodies ``leg{i}``, children of the platform at the attachment points r_i, their frame
  turned by the azimuth phi_i about z (x radial, y tangent); hinge ``leg{i}/hinge`` about
  a_i = e_r x e_z (``(0, -1, 0)`` in the leg frame), its angle the leg's elevation, with
  the config's limits; centre of mass at mid-length;
- quadrotors ``quad{i}``, children of ``leg{i}`` at its end, on the ball joint
  ``quad{i}/ball`` at their centre of mass: the shared quadrotor description
  (:func:`~multilift.envs.sim.builder.add_quadrotor`: rotors for ``rigid_body``,
  world-frame force actuators at the centre for ``ideal_thrust``) and its onboard
  sensors;
- the mocap sensors of the quadrotors and the platform, and the crash contact sensors
  (quadrotor-floor, quadrotor-quadrotor, platform-floor), named as in
  :class:`~multilift.envs.sim.builder.SceneNames` with the load called ``platform``;
- with ``surface.enabled``, a fixed plate ``surface`` to push on.

Geoms carry no mass: every inertial is explicit. The legs do not collide; the platform,
the tool and the quadrotor hulls collide with the floor, the plate and each other.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from multilift.configs.fpr_schema import FprConfig
from multilift.envs.sim.builder import (
    MUJOCO_FIDELITIES,
    WORLD_SITE,
    SceneNames,
    add_measurement_sensors,
    add_quadrotor,
    new_spec,
)

_COLLIDE = (1, 1 | 2)


@dataclass(frozen=True)
class FprNames:
    """Names of the FPR scene's elements (quadrotors, sensors: :meth:`scene`)."""

    platform: str = "platform"
    root: str = "platform/root"
    end_effector: str = "platform/ee"
    tool: str = "platform/tool"
    tool_force: str = "platform/tool/force"
    surface: str = "surface"

    @staticmethod
    def scene() -> SceneNames:
        """The shared names: quadrotors, mocap and crash sensors, the load ``platform``."""
        return SceneNames(3, 0, load="platform")

    @staticmethod
    def leg(i: int) -> str:
        """Body of leg ``i``."""
        return f"leg{i}"

    @staticmethod
    def hinge(i: int) -> str:
        """Hinge joint of leg ``i`` at the platform."""
        return f"leg{i}/hinge"

    @staticmethod
    def quad(i: int) -> str:
        """Body of quadrotor ``i``."""
        return f"quad{i}"

    @staticmethod
    def ball(i: int) -> str:
        """Ball joint of quadrotor ``i`` at its leg's end."""
        return f"quad{i}/ball"


def _set_inertial(body: mujoco.MjsBody, mass: float, inertia: tuple[float, ...],
                  pos: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
    """Give ``body`` an explicit inertial (kg, kg m^2) at ``pos`` (m, body frame)."""
    body.mass = mass
    body.inertia = list(inertia)
    body.ipos = list(pos)
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    body.explicitinertial = True


def build_fpr_spec(cfg: FprConfig, fidelity: str = "rigid_body",
                   meas_rate_hz: float | None = None, meas_latency_s: float = 0.0,
                   ) -> tuple[mujoco.MjSpec, FprNames]:
    """The FPR's MjSpec and its names.

    At ``qpos0`` the legs are level (elevation 0); :func:`home_qpos` gives the home
    configuration.

    Args:
        cfg: The FPR config.
        fidelity: ``rigid_body`` (rotors) or ``ideal_thrust`` (force at the centres).
        meas_rate_hz: Mocap sampling rate (Hz); ``None`` samples every physics step.
        meas_latency_s: Mocap latency (s).
    """
    if fidelity not in MUJOCO_FIDELITIES:
        raise ValueError(f"fidelity={fidelity!r} must be one of {MUJOCO_FIDELITIES}")
    names, scene = FprNames(), FprNames.scene()
    spec = new_spec(cfg.name, cfg.physics.rate_hz, cfg.physics.gravity)
    spec.compiler.degree = False  # angles (joint ranges) in radians
    spec.stat.extent = 3.0
    spec.stat.center = list(cfg.home_position)
    world = spec.worldbody
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20.0, 20.0, 0.1],
                   contype=_COLLIDE[0], conaffinity=_COLLIDE[1], rgba=[0.55, 0.6, 0.65, 1])
    world.add_site(name=WORLD_SITE, size=[0.001, 0, 0])
    world.add_light(pos=[0, 0, 6], dir=[0, 0, -1], diffuse=[0.8, 0.8, 0.8])
    camera = world.add_camera(
        name="track", pos=[3.0, -3.0, 2.5], xyaxes=[0.707, 0.707, 0, -0.35, 0.35, 0.87])
    camera.mode = mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODYCOM
    camera.targetbody = names.platform
    surface = cfg.surface
    if surface.enabled:
        world.add_geom(name=names.surface, type=mujoco.mjtGeom.mjGEOM_BOX,
                       pos=[*surface.center, surface.height - 0.01],
                       size=[surface.half_size, surface.half_size, 0.01],
                       contype=_COLLIDE[0], conaffinity=_COLLIDE[1], rgba=[0.6, 0.4, 0.3, 1])

    plat = cfg.platform
    platform = world.add_body(name=names.platform, pos=list(cfg.home_position))
    _set_inertial(platform, plat.mass, plat.inertia)
    platform.add_freejoint(name=names.root)
    platform.add_geom(name=f"{names.platform}/hull", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                      size=[plat.radius, 0.01, 0], contype=_COLLIDE[0],
                      conaffinity=_COLLIDE[1], rgba=[0.3, 0.6, 0.3, 1], mass=0)
    tool = cfg.tool
    platform.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0, 0, -tool.length],
                      size=[0.006, 0, 0], contype=0, conaffinity=0, rgba=[0.2, 0.2, 0.2, 1],
                      mass=0)
    platform.add_geom(name=names.tool, type=mujoco.mjtGeom.mjGEOM_SPHERE,
                      pos=[0, 0, -tool.length], size=[tool.radius, 0, 0], contype=_COLLIDE[0],
                      conaffinity=_COLLIDE[1], rgba=[0.8, 0.2, 0.2, 1], mass=0)
    platform.add_site(name=names.end_effector, pos=[0, 0, -tool.length - tool.radius],
                      size=[0.01, 0, 0])
    # The touch sensor sums the normal forces of the contacts inside its site's volume.
    platform.add_site(name=f"{names.tool}/zone", pos=[0, 0, -tool.length],
                      size=[1.5 * tool.radius, 0, 0], rgba=[0, 0, 0, 0])
    spec.add_sensor(name=names.tool_force, type=mujoco.mjtSensor.mjSENS_TOUCH,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=f"{names.tool}/zone")

    leg_cfg = cfg.leg
    for i, azimuth in enumerate(np.deg2rad(cfg.attachment_azimuths_deg)):
        quat = np.zeros(4)
        mujoco.mju_axisAngle2Quat(quat, np.array([0.0, 0.0, 1.0]), float(azimuth))
        attach = plat.radius * np.array([np.cos(azimuth), np.sin(azimuth), 0.0])
        leg = platform.add_body(name=names.leg(i), pos=list(attach), quat=list(quat))
        _set_inertial(leg, leg_cfg.mass, leg_cfg.inertia, (0.5 * leg_cfg.length, 0.0, 0.0))
        hinge = leg.add_joint(name=names.hinge(i), type=mujoco.mjtJoint.mjJNT_HINGE,
                              axis=[0.0, -1.0, 0.0])
        hinge.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        hinge.range = list(np.deg2rad([leg_cfg.angle_min_deg, leg_cfg.angle_max_deg]))
        hinge.ref = 0.0
        leg.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, leg_cfg.length, 0, 0],
                     size=[0.006, 0, 0], contype=0, conaffinity=0, rgba=[0.2, 0.2, 0.2, 1],
                     mass=0)
        add_quadrotor(spec, scene, i, cfg.quadrotor, np.array([leg_cfg.length, 0.0, 0.0]),
                      fidelity, parent=leg, quat=_inverse_quat(quat))
    add_measurement_sensors(spec, scene, meas_rate_hz, meas_latency_s)
    return spec, names


def _inverse_quat(quat: np.ndarray) -> np.ndarray:
    """Conjugate of a unit quaternion (w, x, y, z): the quadrotor's frame undoes the azimuth."""
    out = np.zeros(4)
    mujoco.mju_negQuat(out, quat)
    return out


def build_fpr_model(cfg: FprConfig, fidelity: str = "rigid_body") -> mujoco.MjModel:
    """The compiled FPR model."""
    spec, _ = build_fpr_spec(cfg, fidelity)
    return spec.compile()


def tree_qpos(model: mujoco.MjModel, q: np.ndarray,
              quad_quats: np.ndarray | None = None) -> np.ndarray:
    """The qpos of the configuration q (10,) with the quadrotors at world orientations.

    Args:
        model: The compiled FPR model.
        q: Platform position (m), quaternion (w x y z) and leg angles (rad), the model's q.
        quad_quats: World orientations of the quadrotors (3, 4); ``None``: level.
    """
    names = FprNames()
    qi, _ = reduced_indices(model)
    qpos = model.qpos0.copy()
    qpos[qi] = q
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    for i in range(3):
        # With the ball at identity the quadrotor has the orientation xquat; the ball's
        # quaternion multiplies it on the right: ball = xquat^-1 (x) wanted.
        adr = model.joint(names.ball(i)).qposadr[0]
        inverse = np.zeros(4)
        mujoco.mju_negQuat(inverse, data.body(names.quad(i)).xquat)
        wanted = np.array([1.0, 0.0, 0.0, 0.0]) if quad_quats is None else quad_quats[i]
        mujoco.mju_mulQuat(qpos[adr:adr + 4], inverse, np.asarray(wanted, dtype=float))
    return qpos


def home_qpos(model: mujoco.MjModel, cfg: FprConfig) -> np.ndarray:
    """The home configuration's qpos.

    Platform level at ``home_position``, legs at ``home_angle_deg``, quadrotors level
    (their ball joints undo the leg's elevation).
    """
    q = np.concatenate([cfg.home_position, [1.0, 0.0, 0.0, 0.0],
                        np.full(3, np.deg2rad(cfg.leg.home_angle_deg))])
    return tree_qpos(model, q)


def reduced_indices(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Indices of q (10,) in ``qpos`` and of nu (9,) in ``qvel`` (the model's order)."""
    names = FprNames()
    root = model.joint(names.root)
    qpos = list(range(root.qposadr[0], root.qposadr[0] + 7))
    dofs = list(range(root.dofadr[0], root.dofadr[0] + 6))
    for i in range(3):
        hinge = model.joint(names.hinge(i))
        qpos.append(int(hinge.qposadr[0]))
        dofs.append(int(hinge.dofadr[0]))
    return np.array(qpos), np.array(dofs)
