"""Build the Flying Parallel Robot as a MuJoCo kinematic tree from its :class:`FprConfig`.

The tree (no loop constraints, so it is exact):

- body ``platform`` on the free joint ``platform/root`` (qpos: position, quaternion;
  qvel: linear velocity in the world frame, angular velocity in the platform frame, the
  order of nu in :mod:`multilift.envs.models.fpr`), its centre of mass at its origin;
  site ``platform/ee`` (the end effector, at its centre);
- bodies ``leg{i}``, children of the platform at the attachment points r_i, their frame
  turned by the azimuth phi_i about z (x radial, y tangent); hinge ``leg{i}/hinge`` about
  a_i = e_r x e_z (``(0, -1, 0)`` in the leg frame), its angle the leg's elevation, with
  the config's limits; centre of mass at mid-length;
- bodies ``quad{i}``, children of ``leg{i}`` at its end, on the ball joint
  ``quad{i}/ball`` at their centre of mass; site ``quad{i}/com`` where the thrust acts.

Geoms carry no mass: every inertial is explicit. The legs do not collide; the platform
and the quadrotor hulls collide with the floor and with each other's hulls. No actuators
yet: the environment adds the quadrotors' thrust.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from multilift.configs.fpr_schema import FprConfig

_COLLIDE = (1, 1)


@dataclass(frozen=True)
class FprNames:
    """Names of the FPR scene's elements."""

    platform: str = "platform"
    root: str = "platform/root"
    end_effector: str = "platform/ee"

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


def build_fpr_spec(cfg: FprConfig) -> tuple[mujoco.MjSpec, FprNames]:
    """The FPR's MjSpec and its names.

    At ``qpos0`` the legs are level (elevation 0); :func:`home_qpos` gives the home
    configuration.
    """
    names = FprNames()
    spec = mujoco.MjSpec()
    spec.modelname = cfg.name
    spec.compiler.degree = False  # angles (joint ranges) in radians
    spec.option.timestep = 1.0 / cfg.rate_hz
    spec.option.gravity = [0.0, 0.0, -cfg.gravity]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.stat.extent = 3.0
    spec.stat.center = list(cfg.home_position)
    world = spec.worldbody
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5.0, 5.0, 0.1],
                   contype=_COLLIDE[0], conaffinity=_COLLIDE[1], rgba=[0.8, 0.8, 0.8, 1])

    plat = cfg.platform
    platform = world.add_body(name=names.platform, pos=list(cfg.home_position))
    _set_inertial(platform, plat.mass, plat.inertia)
    platform.add_freejoint(name=names.root)
    platform.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[plat.radius, 0.01, 0],
                      contype=_COLLIDE[0], conaffinity=_COLLIDE[1],
                      rgba=[0.3, 0.6, 0.3, 1], mass=0)
    platform.add_site(name=names.end_effector, size=[0.01, 0, 0])

    leg_cfg, quad_cfg = cfg.leg, cfg.quadrotor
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
        quad = leg.add_body(name=names.quad(i), pos=[leg_cfg.length, 0.0, 0.0],
                            quat=[float(c) for c in _inverse_quat(quat)])
        _set_inertial(quad, quad_cfg.mass, quad_cfg.inertia)
        quad.add_joint(name=names.ball(i), type=mujoco.mjtJoint.mjJNT_BALL)
        quad.add_site(name=f"{names.quad(i)}/com", size=[0.01, 0, 0])
        quad.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[quad_cfg.radius, 0, 0],
                      contype=_COLLIDE[0], conaffinity=_COLLIDE[1], rgba=[0, 0, 0, 0], mass=0)
        quad.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.06, 0.06, 0.025], contype=0,
                      conaffinity=0, rgba=[0.2, 0.2, 0.25, 1], mass=0)
    return spec, names


def _inverse_quat(quat: np.ndarray) -> np.ndarray:
    """Conjugate of a unit quaternion (w, x, y, z): the quadrotor's frame undoes the azimuth."""
    out = np.zeros(4)
    mujoco.mju_negQuat(out, quat)
    return out


def build_fpr_model(cfg: FprConfig) -> mujoco.MjModel:
    """The compiled FPR model."""
    spec, _ = build_fpr_spec(cfg)
    return spec.compile()


def home_qpos(model: mujoco.MjModel, cfg: FprConfig) -> np.ndarray:
    """The home configuration's qpos.

    Platform level at ``home_position``, legs at ``home_angle_deg``, quadrotors level
    (their ball joints undo the leg's elevation).
    """
    names = FprNames()
    qpos = model.qpos0.copy()
    for i in range(3):
        qpos[model.joint(names.hinge(i)).qposadr[0]] = np.deg2rad(cfg.leg.home_angle_deg)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    for i in range(3):
        # Ball identity gives the quadrotor the orientation xquat; the ball's quaternion
        # multiplies it on the right, so its conjugate levels the quadrotor.
        adr = model.joint(names.ball(i)).qposadr[0]
        mujoco.mju_negQuat(qpos[adr:adr + 4], data.body(names.quad(i)).xquat)
    return qpos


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
