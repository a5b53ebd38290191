"""MuJoCo simulation of a bearing formation: n free quadrotors, no load, optional obstacles.

The scene reuses the cable systems' quadrotor (:func:`~multilift.envs.sim.builder.add_quadrotor`:
four thrust motors with drag torque on named rotor sites, the collision hull) and their
compiled onboard loops (:func:`~multilift.envs.sim.onboard.run_substeps` at the
``velocity`` level with a yaw-rate command: u = k_R (v* - v) and a rate loop on yaw, then
the geometric attitude loop and the mixer at the physics rate, and ``mj_step``, one
compiled call per control period). Obstacles are vertical cylinders ``obstacle{k}``;
crash sensors (MuJoCo ``contact`` sensors) ``crash/quad{i}/floor``,
``crash/quad{i}/quad{k}`` and ``crash/quad{i}/obstacle{k}``.
"""

from __future__ import annotations

import mujoco
import numba as nb
import numpy as np
from numpy.typing import NDArray

from multilift.configs.formation_schema import FormationConfig
from multilift.envs.flight import control
from multilift.envs.flight.control import quadrotor_params
from multilift.envs.flight.rotors import mixer_matrix
from multilift.envs.models import JIT
from multilift.envs.sim import onboard
from multilift.envs.sim.builder import SceneNames, add_quadrotor, new_spec
from multilift.envs.sim.mujoco_capi import as_void_pointer, read_clock

FloatArray = NDArray[np.float64]


def _crash_pairs(names: SceneNames, n_obstacles: int) -> list[tuple[str, str, str]]:
    """(sensor, geom, geom): quadrotor-floor, quadrotor-quadrotor, quadrotor-obstacle."""
    hull = [f"{names.quad(i)}/hull" for i in range(names.n)]
    pairs = [(f"crash/{names.quad(i)}/floor", hull[i], "floor") for i in range(names.n)]
    pairs += [(f"crash/{names.quad(i)}/{names.quad(k)}", hull[i], hull[k])
              for i in range(names.n) for k in range(i + 1, names.n)]
    pairs += [(f"crash/{names.quad(i)}/obstacle{k}", hull[i], f"obstacle{k}")
              for i in range(names.n) for k in range(n_obstacles)]
    return pairs


def build_formation_spec(cfg: FormationConfig, positions: FloatArray) -> tuple[mujoco.MjSpec,
                                                                               SceneNames]:
    """The scene of ``cfg`` with the agents at ``positions`` (n, 3), m."""
    names = SceneNames(cfg.n_agents, 0)
    spec = new_spec(cfg.name.replace("/", "_"), cfg.physics.rate_hz, cfg.physics.gravity)
    world = spec.worldbody
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[40, 40, 0.1],
                   rgba=[0.55, 0.6, 0.65, 1], contype=1 | 2, conaffinity=1 | 2)
    world.add_light(pos=[0, 0, 10], dir=[0, 0, -1], diffuse=[0.8, 0.8, 0.8])
    center = np.asarray(positions).mean(axis=0)
    world.add_camera(name="track", pos=list(center + [6.0, -6.0, 5.0]),
                     xyaxes=[0.707, 0.707, 0, -0.4, 0.4, 0.82])
    for k, obs in enumerate(cfg.obstacles):
        world.add_geom(name=f"obstacle{k}", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                       pos=[obs.center[0], obs.center[1], obs.height / 2],
                       size=[obs.radius, obs.height / 2, 0], rgba=[0.6, 0.3, 0.3, 1],
                       contype=2, conaffinity=1)
    for i in range(cfg.n_agents):
        add_quadrotor(spec, names, i, cfg.quadrotor, positions[i], "rigid_body")
    for name, geom1, geom2 in _crash_pairs(names, len(cfg.obstacles)):
        spec.add_sensor(name=name, type=mujoco.mjtSensor.mjSENS_CONTACT,
                        objtype=mujoco.mjtObj.mjOBJ_GEOM, objname=geom1,
                        reftype=mujoco.mjtObj.mjOBJ_GEOM, refname=geom2, intprm=[1, 0, 1])
    return spec, names


class FormationSimulation:
    """The MuJoCo scene of a formation and one control period of its onboard loops.

    Args:
        cfg: The formation config.
        positions: Positions (n, 3) the scene is built at, m.
    """

    def __init__(self, cfg: FormationConfig, positions: FloatArray) -> None:
        ratio = cfg.physics.rate_hz / cfg.control_rate_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(f"control_rate_hz={cfg.control_rate_hz} must divide physics."
                             f"rate_hz={cfg.physics.rate_hz} (allowed: rate_hz/k, k >= 1)")
        self.cfg, self.n = cfg, cfg.n_agents
        self.n_substeps = int(round(ratio))
        spec, self.names = build_formation_spec(cfg, np.asarray(positions, dtype=float))
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._params = quadrotor_params(cfg.quadrotor, self.n)
        self._mixer_inv = np.linalg.inv(mixer_matrix(cfg.quadrotor))
        self._adr = np.zeros((self.n, 3), dtype=np.int64)
        for i in range(self.n):
            jid = m.joint(f"quad{i}/root").id
            self._adr[i] = (m.jnt_qposadr[jid], m.jnt_dofadr[jid],
                            m.actuator(self.names.rotor(i, 0)).id)
        self._body = np.array([m.body(f"quad{i}").id for i in range(self.n)])
        pairs = _crash_pairs(self.names, len(cfg.obstacles))
        self._crash_adr = np.array([m.sensor_adr[m.sensor(s).id] for s, _, _ in pairs])
        self._crash_kind = np.array([0] * self.n + [1] * (self.n * (self.n - 1) // 2)
                                    + [2] * (self.n * len(cfg.obstacles)))
        self._command = np.zeros((self.n, 4))
        self._observer = np.zeros((self.n, 9))
        self._bias = np.zeros((self.n, 3))
        self.saturated = np.zeros(self.n, dtype=np.bool_)
        # Free-flying: the onboard loops read qpos and qvel (no onboard sensor addresses).
        self._onboard_sensors = np.full((self.n, 4), -1, dtype=np.int64)

    @property
    def timestep(self) -> float:
        """Physics timestep, s."""
        return float(self.model.opt.timestep)

    @property
    def dt(self) -> float:
        """Control period, s."""
        return self.timestep * self.n_substeps

    def reset(self, positions: FloatArray, yaws: FloatArray) -> None:
        """Put the agents at ``positions`` (n, 3), m, level with ``yaws`` (n,), rad, at rest."""
        mujoco.mj_resetData(self.model, self.data)
        d = self.data
        for i in range(self.n):
            qa = self._adr[i, 0]
            d.qpos[qa: qa + 3] = positions[i]
            d.qpos[qa + 3: qa + 7] = [np.cos(yaws[i] / 2), 0.0, 0.0, np.sin(yaws[i] / 2)]
        self._observer[:] = 0.0
        self._command[:] = 0.0
        self.saturated[:] = False
        mujoco.mj_forward(self.model, d)

    def load_command(self, command: FloatArray) -> None:
        """Set the coming period's ``command`` (n, 4) and clear the saturation flags."""
        self._command[:] = command
        self.saturated[:] = False

    def step(self, command: FloatArray) -> None:
        """Hold ``command`` (n, 4): v* (m/s, world frame) and yaw rate (rad/s), one period."""
        self.load_command(command)
        self.advance()

    def advance(self) -> None:
        """One control period with the loaded command."""
        d = self.data
        onboard.run_substeps(
            self.model._address, d._address, self.n_substeps, control.VELOCITY_YAW_RATE, True,
            self._command, self._bias, self._params, self._mixer_inv, self._adr, d.qpos,
            d.qvel, d.ctrl, self._observer, self.timestep, self.cfg.physics.gravity,
            self.saturated, d.sensordata, self._onboard_sensors)

    def physical_state(self) -> dict[str, FloatArray]:
        """The true state, SI, world frame (the contract's keys of a system without a load).

        ``time``, ``quad_pos`` (n, 3), ``quad_vel`` (n, 3), ``quad_quat`` (n, 4, w x y z),
        ``quad_omega`` (n, 3, body frame), ``thrust`` (n, 3, world-frame rotor force) and
        ``yaw`` (n,), rad. Fresh copies.
        """
        d = self.data
        qa, va, ca = self._adr[:, 0], self._adr[:, 1], self._adr[:, 2]
        pos = d.qpos[qa[:, None] + np.arange(3)]
        quat = d.qpos[qa[:, None] + 3 + np.arange(4)]
        vel = d.qvel[va[:, None] + np.arange(3)]
        omega = d.qvel[va[:, None] + 3 + np.arange(3)]
        rotor = d.actuator_force[ca[:, None] + np.arange(4)].sum(axis=1)
        axis = d.xmat[self._body].reshape(self.n, 3, 3)[:, :, 2]
        w, x, y, z = quat.T
        yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        return {"time": np.array(d.time), "quad_pos": pos, "quad_vel": vel, "quad_quat": quat,
                "quad_omega": omega, "thrust": rotor[:, None] * axis, "yaw": yaw}

    def contacts(self) -> tuple[bool, bool, bool]:
        """Crash contacts now: (quadrotor-floor, quadrotor-quadrotor, quadrotor-obstacle)."""
        found = self.data.sensordata[self._crash_adr] > 0
        floor, quad, obstacle = (bool(np.any(found[self._crash_kind == k])) for k in range(3))
        return floor, quad, obstacle


class FormationBatch:
    """N formation simulations of one config stepped together in compiled threads.

    The period of every copy runs in one numba ``prange``
    (:func:`~multilift.envs.sim.onboard.run_substeps_batch`: each copy's onboard loops and
    ``mj_step`` in one thread, bit-identical to :meth:`FormationSimulation.step`). The
    copies' commands, observer states and saturation flags become rows of the batch's
    arrays (each simulation keeps views of its row), so that a copy stepped alone or reset
    reads and writes the same memory.

    Args:
        sims: The copies (one config, so one model: copy 0's steps them all).
    """

    def __init__(self, sims: list[FormationSimulation]) -> None:
        first = sims[0]
        m = first.model
        for k, sim in enumerate(sims):
            if (sim.model.nq, sim.model.nv, sim.model.nu, sim.model.nsensordata) != (
                    m.nq, m.nv, m.nu, m.nsensordata) or sim.n_substeps != first.n_substeps:
                raise ValueError(f"simulation {k} is not of the first one's scene")
        self.sims, self.first = sims, first
        self.command = np.stack([s._command for s in sims])
        self.observer = np.stack([s._observer for s in sims])
        self.saturated = np.stack([s.saturated for s in sims])
        self._bias = np.zeros((len(sims), first.n, 3))
        for e, sim in enumerate(sims):
            sim._command, sim._observer, sim.saturated = (
                self.command[e], self.observer[e], self.saturated[e])
        self._data_ptrs = np.array([s.data._address for s in sims], dtype=np.int64)
        self._field_ptrs = np.array([[s.data.qpos.ctypes.data, s.data.qvel.ctypes.data,
                                      s.data.ctrl.ctypes.data, s.data.sensordata.ctypes.data]
                                     for s in sims], dtype=np.int64)
        self._sizes = np.array([m.nq, m.nv, m.nu, m.nsensordata], dtype=np.int64)
        self._all = np.arange(len(sims))

    def step(self, rows: NDArray[np.int64]) -> None:
        """One control period of copies ``rows`` with their loaded commands."""
        whole = rows.size == self._all.size
        sel: slice | NDArray[np.int64] = slice(None) if whole else rows  # a slice is a view
        observer, saturated = self.observer[sel], self.saturated[sel]
        s = self.first
        onboard.run_substeps_batch(
            s.model._address, self._data_ptrs[sel], self._field_ptrs[sel], self._sizes,
            s.n_substeps, control.VELOCITY_YAW_RATE, True, self.command[sel], self._bias[sel],
            s._params, s._mixer_inv, s._adr, observer, s.timestep, s.cfg.physics.gravity,
            saturated, s._onboard_sensors)
        if not whole:  # fancy indexing copied the rows: write the state back
            self.observer[rows], self.saturated[rows] = observer, saturated


class FormationReadout:
    """The true states of N formation simulations of one scene, read in one compiled call.

    The arrays hold one row per copy (SI, world frame; as
    :meth:`FormationSimulation.physical_state`): ``time`` (N,), s, ``pos``, ``vel`` (N, n,
    3), ``quat`` (N, n, 4, w x y z), ``omega`` (N, n, 3, body frame), ``thrust`` (N, n, 3,
    the world-frame rotor force), ``contacts`` (N, 3: quadrotor-floor, -quadrotor,
    -obstacle) and ``yaw_args`` (N, n, 2): the arguments (y, x) of the yaw's atan2, which
    the caller evaluates with numpy's ``arctan2`` (numpy's SIMD atan2 and libm's, which
    compiled code calls, differ in the last bit).

    Args:
        sims: The copies (one config, so one scene).
    """

    def __init__(self, sims: list[FormationSimulation]) -> None:
        first = sims[0]
        self.model_ptr = first.model._address
        self._data_ptrs = np.array([s.data._address for s in sims], dtype=np.int64)
        self._field_ptrs = np.array([[s.data.qpos.ctypes.data, s.data.qvel.ctypes.data,
                                      s.data.actuator_force.ctypes.data,
                                      s.data.xmat.ctypes.data, s.data.sensordata.ctypes.data]
                                     for s in sims], dtype=np.int64)
        m = first.model
        self._sizes = np.array([m.nq, m.nv, m.nu, 9 * m.nbody, m.nsensordata], dtype=np.int64)
        self._adr, self._body = first._adr, first._body
        self._crash_adr, self._crash_kind = first._crash_adr, first._crash_kind
        num, n = len(sims), first.n
        self.time = np.zeros(num)
        self.pos, self.vel = np.zeros((num, n, 3)), np.zeros((num, n, 3))
        self.quat, self.omega = np.zeros((num, n, 4)), np.zeros((num, n, 3))
        self.thrust = np.zeros((num, n, 3))
        self.contacts = np.zeros((num, 3), dtype=np.bool_)
        self.yaw_args = np.zeros((num, n, 2))

    def read(self, rows: NDArray[np.int64]) -> None:
        """Fill the rows ``rows`` from their copies' MjData."""
        _read_states(self.model_ptr, self._data_ptrs, self._field_ptrs, self._sizes, rows,
                     self._adr, self._body, self._crash_adr, self._crash_kind, self.time,
                     self.pos, self.vel, self.quat, self.omega, self.thrust, self.contacts,
                     self.yaw_args)


@nb.njit(**JIT)
def _read_states(model_ptr: int, data_ptrs: np.ndarray, field_ptrs: np.ndarray,
                 sizes: np.ndarray, rows: np.ndarray, adr: np.ndarray, body: np.ndarray,
                 crash_adr: np.ndarray, crash_kind: np.ndarray, time: np.ndarray,
                 pos: np.ndarray, vel: np.ndarray, quat: np.ndarray, omega: np.ndarray,
                 thrust: np.ndarray, contacts: np.ndarray, yaw_args: np.ndarray) -> None:
    """:meth:`FormationSimulation.physical_state` of copies ``rows``, into their rows.

    The operations are the numpy method's, in its order, so the numbers are its own.
    """
    for e in rows:
        qpos = nb.carray(as_void_pointer(field_ptrs[e, 0]), (sizes[0],), np.float64)
        qvel = nb.carray(as_void_pointer(field_ptrs[e, 1]), (sizes[1],), np.float64)
        force = nb.carray(as_void_pointer(field_ptrs[e, 2]), (sizes[2],), np.float64)
        xmat = nb.carray(as_void_pointer(field_ptrs[e, 3]), (sizes[3],), np.float64)
        sensordata = nb.carray(as_void_pointer(field_ptrs[e, 4]), (sizes[4],), np.float64)
        time[e] = read_clock(model_ptr, data_ptrs[e])
        for i in range(adr.shape[0]):
            qa, va, ca = adr[i, 0], adr[i, 1], adr[i, 2]
            for a in range(3):
                pos[e, i, a] = qpos[qa + a]
                vel[e, i, a] = qvel[va + a]
                omega[e, i, a] = qvel[va + 3 + a]
            for a in range(4):
                quat[e, i, a] = qpos[qa + 3 + a]
            rotor = ((force[ca] + force[ca + 1]) + force[ca + 2]) + force[ca + 3]
            for a in range(3):  # the body z axis: column 2 of the row-major xmat
                thrust[e, i, a] = rotor * xmat[9 * body[i] + 3 * a + 2]
            w, x, y, z = quat[e, i, 0], quat[e, i, 1], quat[e, i, 2], quat[e, i, 3]
            yaw_args[e, i, 0] = 2.0 * (w * z + x * y)
            yaw_args[e, i, 1] = 1.0 - 2.0 * (y * y + z * z)
        contacts[e, :] = False
        for k in range(crash_adr.shape[0]):
            if sensordata[crash_adr[k]] > 0:
                contacts[e, crash_kind[k]] = True
