"""The simulation object: one MuJoCo scene of a cable system and its onboard loops.

:class:`CableSimulation` owns ``MjModel``/``MjData``, steps one control period at a time
through the compiled :func:`~multilift.envs.sim.onboard.run_substeps`, and gives named
accessors over the physics (``physical_state()``, ``measured_state()``). The Gymnasium
and PettingZoo adapters are thin layers over it.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from multilift.configs.schema import SystemConfig
from multilift.envs.flight import control, shared_rows, state_row
from multilift.envs.flight.control import quadrotor_params
from multilift.envs.flight.rotors import mixer_matrix
from multilift.envs.flight.state_row import StateLayout
from multilift.envs.sim import onboard
from multilift.envs.sim.builder import ONBOARD_KINDS, SceneNames, build_spec
from multilift.envs.sim.walls import WallMonitor

FloatArray = NDArray[np.float64]
#: A cable this close to its length limit at reset (m) is taut: :meth:`CableSimulation.
#: _preload_cables` puts its limit in force.
_TAUT_TOLERANCE = 1e-6
#: The first stretch (m) of the preload (it makes the limit's constraint rows exist) and
#: its number of solves (imp varies little with the stretch: two converge to 1e-12 m).
_PRELOAD_SEED = 1e-9
_PRELOAD_ITERATIONS = 3


@dataclass(frozen=True)
class ContactEvents:
    """Contacts that end an episode, found at the end of a control period."""

    quad_quad: bool
    quad_ground: bool
    load_ground: bool

    @property
    def any(self) -> bool:
        """True if any crash contact is present."""
        return self.quad_quad or self.quad_ground or self.load_ground


class CableSimulation:
    """MuJoCo simulation of n quadrotors, m cables and a load, built from a config.

    Subclasses build other scenes of quadrotors and a load through :meth:`_build_spec`
    and :meth:`_set_configuration` (the FPR: :class:`~multilift.envs.sim.fpr_simulation.
    FprSimulation`); :attr:`mount` says how its quadrotors are held (``free`` or, for
    ``ideal_thrust``, ``slide``; ``ball`` on the FPR's legs).

    Args:
        cfg: The system config (the truth; the controller's nominal model may differ).
        quad_positions: Initial quadrotor positions (n, 3), m.
        load_position: Initial load position (3,), m.
        load_quat: Initial load orientation (4,), w x y z.
        fidelity: ``rigid_body`` (rotors and onboard attitude loop) or ``ideal_thrust``.
        action_level: ``thrust_vector``, ``acceleration``, ``velocity`` or ``rotor``.
        control_rate_hz: Rate of :meth:`step` calls; must divide the physics rate.
        meas_rate_hz: Mocap sampling rate of :meth:`measured_state`, Hz (``None``: every
            physics step).
        meas_latency_s: Mocap latency, s.
    """

    def __init__(
        self,
        cfg: SystemConfig,
        quad_positions: FloatArray,
        load_position: FloatArray,
        load_quat: FloatArray,
        fidelity: str = "rigid_body",
        action_level: str = "thrust_vector",
        control_rate_hz: float = 100.0,
        meas_rate_hz: float | None = None,
        meas_latency_s: float = 0.0,
    ) -> None:
        if action_level not in control.LEVEL_CODE:
            raise ValueError(f"action_level={action_level!r} must be one of {control.LEVELS}")
        if action_level == "rotor" and fidelity != "rigid_body":
            raise ValueError("action_level='rotor' needs fidelity='rigid_body'")
        if not (np.isfinite(control_rate_hz) and control_rate_hz > 0):
            raise ValueError(
                f"control_rate_hz={control_rate_hz} must be a positive rate (Hz) dividing "
                f"physics.rate_hz={cfg.physics.rate_hz}"
            )
        ratio = cfg.physics.rate_hz / control_rate_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"control_rate_hz={control_rate_hz} must divide physics.rate_hz="
                f"{cfg.physics.rate_hz} (allowed: {cfg.physics.rate_hz}/k for integer k >= 1)"
            )
        self.cfg = cfg
        self.fidelity = fidelity
        self.action_level = action_level
        self.n_substeps = int(round(ratio))
        self.n, self.m = cfg.n_quadrotors, cfg.m_cables
        spec, self.names = self._build_spec(
            cfg, np.asarray(quad_positions), np.asarray(load_position),
            np.asarray(load_quat), fidelity, meas_rate_hz, meas_latency_s,
        )
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self._level_code = control.LEVEL_CODE[action_level]
        self._params = quadrotor_params(cfg.quadrotor, self.n)
        self._mixer_inv = np.linalg.inv(mixer_matrix(cfg.quadrotor))
        self._index_model()
        walls = getattr(cfg, "walls", None)  # cable systems' configs have walls; the FPR's not
        #: Contacts and clearances with the walls (``None`` without walls).
        self.walls = None if walls is None else WallMonitor(
            self.model, cfg, self.names.hulls(), float(np.asarray(load_position)[0]))
        self._observer = np.zeros((self.n, 9))
        self._command = np.zeros((self.n, 4 if action_level == "rotor" else 3))
        self.bias_force = np.zeros((self.n, 3))
        self.saturated = np.zeros(self.n, dtype=np.bool_)
        self.reset()

    # ------------------------------------------------------------------ set-up
    #: Free-flying quadrotors (slide joints for ``ideal_thrust``); ``ball`` on a parent.
    mount = "free"

    def _build_spec(self, cfg: SystemConfig, quad_positions: FloatArray,
                    load_position: FloatArray, load_quat: FloatArray, fidelity: str,
                    meas_rate_hz: float | None, meas_latency_s: float,
                    ) -> tuple[mujoco.MjSpec, SceneNames]:
        """The scene's MjSpec and its names (the cable system of ``cfg``)."""
        return build_spec(cfg, quad_positions, load_position, load_quat, fidelity,
                          meas_rate_hz, meas_latency_s)

    def _index_model(self) -> None:
        m, names = self.model, self.names
        rigid = self.fidelity == "rigid_body"
        ball = self.mount == "ball"
        self._adr = np.zeros((self.n, 3), dtype=np.int64)
        sensors = np.full((self.n, 4), -1, dtype=np.int64)
        for i in range(self.n):
            jname = f"quad{i}/ball" if ball else f"quad{i}/root" if rigid else f"quad{i}/x"
            jid = m.joint(jname).id
            act = names.rotor(i, 0) if rigid else f"quad{i}/fx"
            self._adr[i] = (m.jnt_qposadr[jid], m.jnt_dofadr[jid], m.actuator(act).id)
            if ball:
                sensors[i] = [m.sensor_adr[m.sensor(names.onboard(i, kind)).id]
                              for kind, _, _ in ONBOARD_KINDS]
        root = m.joint(f"{names.load}/root").id
        self._load_qadr, self._load_vadr = m.jnt_qposadr[root], m.jnt_dofadr[root]
        self._quad_body = np.array([m.body(f"quad{i}").id for i in range(self.n)], dtype=np.int64)
        self.layout = StateLayout(
            n=self.n,
            m=self.m,
            rigid=rigid,
            adr=self._adr,
            quad_body=self._quad_body,
            quad_origin=(m.body_pos[self._quad_body].copy() if not (rigid or ball)
                         else np.zeros((self.n, 3))),
            load_adr=np.array([self._load_qadr, self._load_vadr], dtype=np.int64),
            tension_adr=np.array(
                [m.sensor_adr[m.sensor(names.tension(j)).id] for j in range(self.m)],
                dtype=np.int64,
            ),
            meas_idx=np.concatenate([
                np.array(
                    [m.sensor_adr[m.sensor(names.meas(b, kind)).id] for b in names.bodies()]
                )[:, None] + np.arange(width)
                for kind, width in (("pos", 3), ("quat", 4), ("linvel", 3), ("angvel", 3))
            ], axis=1).astype(np.int64),
            crash_adr=np.array([m.sensor_adr[m.sensor(name).id] for name, _, _ in
                                names.crash_pairs()], dtype=np.int64),
            quad_sensors=sensors,
        )
        self._row = np.zeros(self.layout.row_size)
        self._load_body = m.body(names.load).id
        # The built values that set_physical_scales scales (domain randomisation).
        self._built = {"body_mass": m.body_mass.copy(), "body_inertia": m.body_inertia.copy(),
                       "actuator_gear": m.actuator_gear.copy(),
                       "actuator_dynprm": m.actuator_dynprm.copy(),
                       "tendon_range": m.tendon_range.copy()}

    def set_physical_scales(self, payload_mass: float = 1.0,
                            quad_mass: FloatArray | float = 1.0, thrust: float = 1.0,
                            cable_length: float = 1.0, motor_time_constant: float = 1.0,
                            ) -> None:
        """Scale this simulation's physical parameters relative to the built model.

        The load mass and inertia, each quadrotor's mass and inertia ((n,) or one scale),
        every rotor's thrust and drag torque (actuator gear), every cable's length and the
        rotors' lag time constant; the defaults restore the built model.
        The step kernel reads this copy's own MjModel, so copies of a batch may differ.
        """
        m, built = self.model, self._built
        quad = np.broadcast_to(np.asarray(quad_mass, dtype=float), (self.n,))
        scale = np.ones(m.nbody)
        scale[self._load_body] = payload_mass
        scale[self._quad_body] = quad
        m.body_mass[:] = built["body_mass"] * scale
        m.body_inertia[:] = built["body_inertia"] * scale[:, None]
        m.actuator_gear[:] = built["actuator_gear"] * thrust
        m.tendon_range[:, 1] = built["tendon_range"][:, 1] * cable_length
        m.actuator_dynprm[:, 0] = built["actuator_dynprm"][:, 0] * motor_time_constant

    # ------------------------------------------------------------------ state
    @property
    def timestep(self) -> float:
        """Physics timestep (s)."""
        return float(self.model.opt.timestep)

    @property
    def dt(self) -> float:
        """Control period (s)."""
        return self.timestep * self.n_substeps

    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return float(self.data.time)

    @property
    def quad_dof_addresses(self) -> NDArray[np.int64]:
        """First dof (qvel) address of each quadrotor's translation (n,)."""
        return self._adr[:, 1].copy()

    @property
    def last_command(self) -> FloatArray:
        """The physical command held during the last :meth:`step` (n, 3 or 4)."""
        return self._command.copy()

    #: The arrays shared with the step kernel: its name -> this simulation's attribute.
    KERNEL_ROWS = {"command": "_command", "bias": "bias_force", "observer": "_observer",
                   "saturated": "saturated"}

    def kernel_rows(self) -> dict[str, NDArray[np.generic]]:
        """The per-copy arrays the step kernel steps, by its names (:data:`KERNEL_ROWS`).

        ``command`` (n, 3 or 4: the held physical command), ``bias`` (n, 3, N: the
        low-level force bias), ``observer`` (n, 9: the momentum observers' state),
        ``saturated`` (n,: thrust limits hit during the period). Live arrays, not copies.
        """
        return shared_rows.held_rows(self, self.KERNEL_ROWS)

    def bind_kernel_rows(self, rows: dict[str, NDArray[np.generic]]) -> None:
        """Hold the step kernel's rows of :meth:`kernel_rows` instead, keeping the values.

        See :func:`~multilift.envs.flight.shared_rows.bind_rows`.
        """
        shared_rows.bind_rows(self, self.KERNEL_ROWS, rows)

    def reset(
        self,
        quad_positions: FloatArray | None = None,
        load_position: FloatArray | None = None,
        load_quat: FloatArray | None = None,
        quad_quats: FloatArray | None = None,
        quad_velocities: FloatArray | None = None,
        load_velocity: FloatArray | None = None,
        rotor_thrusts: FloatArray | None = None,
        external_forces: FloatArray | None = None,
    ) -> None:
        """Reset to the built configuration, or to the given one, at rest unless told.

        ``quad_quats`` (n, 4, w x y z) applies to ``rigid_body`` quadrotors only;
        ``rotor_thrusts`` (n,), N per rotor, sets the ``rigid_body`` rotors' commands (and
        starts lagged rotors, motor_time_constant > 0, spinning at that thrust instead of
        at rest); ``external_forces`` (n, 3), N, is the static cable pull on each
        quadrotor, as a vehicle that was hovering before the episode would have it: it
        starts the onboard momentum observers at that estimate, the ``ideal_thrust``
        commands at m g e_z - pull, and each taut cable's limit in force at its share of
        the pull (:meth:`_preload_cables`), so the first physics step carries the static
        tensions.
        """
        mujoco.mj_resetData(self.model, self.data)
        self._set_configuration(quad_positions, load_position, load_quat, quad_quats,
                                quad_velocities, load_velocity)
        d = self.data
        lo, hi = self.cfg.quadrotor.min_thrust / 4, self.cfg.quadrotor.max_thrust / 4
        if rotor_thrusts is not None and self.fidelity == "rigid_body":
            d.ctrl[:] = np.repeat(np.clip(rotor_thrusts, lo, hi), 4)
            if self.model.na > 0:
                d.act[:] = d.ctrl
        if external_forces is not None and self.fidelity != "rigid_body":
            weight = self.cfg.quadrotor.mass * self.cfg.physics.gravity
            d.ctrl[:] = np.ravel(np.array([0.0, 0.0, weight]) - np.asarray(external_forces))
        if external_forces is not None and self.m > 0:
            self._preload_cables(np.asarray(external_forces, dtype=float))
        self.bias_force[:] = 0.0
        self.saturated[:] = False
        mujoco.mj_forward(self.model, d)
        self._observer[:] = 0.0
        self._observer[:, 0:3] = self.cfg.quadrotor.mass * self.physical_state()["quad_vel"]
        k_obs = self.cfg.quadrotor.observer_gain
        if external_forces is not None and k_obs > 0:
            # r = K_o (m v - m v_0 - I) equals the estimate at v = v_0 when I = -r / K_o.
            self._observer[:, 6:9] = external_forces
            self._observer[:, 3:6] = -np.asarray(external_forces) / k_obs
        self._fill_sensor_history()
        mujoco.mj_forward(self.model, d)

    def _set_configuration(
        self, quad_positions: FloatArray | None, load_position: FloatArray | None,
        load_quat: FloatArray | None, quad_quats: FloatArray | None,
        quad_velocities: FloatArray | None, load_velocity: FloatArray | None,
    ) -> None:
        """Write the given poses and velocities into the reset ``qpos``/``qvel``."""
        d = self.data
        for i in range(self.n):
            qa, va = self._adr[i, 0], self._adr[i, 1]
            if quad_positions is not None:
                if self.fidelity == "rigid_body":
                    d.qpos[qa: qa + 3] = quad_positions[i]
                else:
                    d.qpos[qa: qa + 3] = np.asarray(quad_positions[i]) - self.model.body_pos[
                        self._quad_body[i]
                    ]
            if quad_quats is not None and self.fidelity == "rigid_body":
                d.qpos[qa + 3: qa + 7] = quad_quats[i]
            if quad_velocities is not None:
                d.qvel[va: va + 3] = quad_velocities[i]
        if load_position is not None:
            d.qpos[self._load_qadr: self._load_qadr + 3] = load_position
        if load_quat is not None:
            d.qpos[self._load_qadr + 3: self._load_qadr + 7] = load_quat
        if load_velocity is not None:
            d.qvel[self._load_vadr: self._load_vadr + 3] = load_velocity

    def _preload_cables(self, pull: FloatArray) -> None:
        """Put each taut cable's length limit in force at its share of the static pull.

        The start leaves a taut cable exactly at its length limit, where MuJoCo's limit
        constraint is not yet active: its first physics step would carry no tension, the
        next a jolt, and the load would drop. Each quadrotor's pull (n, 3), N, is split into
        its taut cables' tensions t_j along them (least squares), and the quadrotor moves
        away from the load by the stretch at which the soft limit holds t_j at rest. At
        zero velocity and acceleration MuJoCo's solver gives f = a_ref / R with
        a_ref = -k imp pos (its soft-constraint model, ``pos`` < 0 stretched), so
        pos = -R t / (k imp), a few micrometres; k, imp and R are read from the limit's own
        constraint rows, and the solve is repeated as imp varies with pos.
        """
        m, d = self.model, self.data
        mujoco.mj_forward(m, d)
        tendons = np.array([m.tendon(self.names.cable(j)).id for j in range(self.m)])
        owner = np.array([c.quadrotor for c in self.cfg.cables])
        quad_site = np.array([m.site(f"quad{i}/com").id for i in owner])
        anchor = np.array([m.site(f"{self.names.load}/anchor{j}").id for j in range(self.m)])
        arm = d.site_xpos[quad_site] - d.site_xpos[anchor]
        u = arm / np.linalg.norm(arm, axis=1, keepdims=True)  # load to quadrotor
        taut = np.abs(d.ten_length[tendons] - m.tendon_range[tendons, 1]) < _TAUT_TOLERANCE
        tension = np.zeros(self.m)
        for i in range(self.n):
            own = np.flatnonzero((owner == i) & taut)
            if own.size:
                # The pull on quadrotor i is sum_j t_j (-u_j) over its cables.
                tension[own] = np.linalg.lstsq(-u[own].T, pull[i], rcond=None)[0]
        tension = np.maximum(tension, 0.0)
        if not np.any(tension > 0.0):
            return
        base = d.qpos[self._adr[:, 0, None] + np.arange(3)].copy()
        cable_of = np.full(m.ntendon, -1)
        cable_of[tendons] = np.arange(self.m)

        def stretch_to(stretch: FloatArray) -> None:
            for i in range(self.n):  # the least move of quadrotor i giving its stretches
                own = np.flatnonzero(owner == i)
                if own.size:
                    move = np.linalg.lstsq(u[own], stretch[own], rcond=None)[0]
                    d.qpos[self._adr[i, 0]: self._adr[i, 0] + 3] = base[i] + move

        stretch = np.where(tension > 0.0, _PRELOAD_SEED, 0.0)
        for _ in range(_PRELOAD_ITERATIONS):
            stretch_to(stretch)
            mujoco.mj_forward(m, d)
            rows = np.flatnonzero(d.efc_type == mujoco.mjtConstraint.mjCNSTR_LIMIT_TENDON)
            cable = cable_of[d.efc_id[rows]]
            k, imp = d.efc_KBIP[rows, 0], d.efc_KBIP[rows, 2]
            stretch[cable] = d.efc_R[rows] * tension[cable] / (k * imp)
        stretch_to(stretch)

    def _fill_sensor_history(self) -> None:
        """Fill delayed sensors' histories with the present state (no zeros at t=0)."""
        m, d = self.model, self.data
        bodies = list(self._quad_body) + [self._load_body]
        vel6 = np.zeros(6)
        for k, body in enumerate(bodies):
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, body, vel6, 0)
            values = {
                "pos": d.xpos[body], "quat": d.xquat[body], "linvel": vel6[3:],
                "angvel": vel6[:3],
            }
            for kind, value in values.items():
                sid = m.sensor(self.names.meas(self.names.bodies()[k], kind)).id
                nsample = int(m.sensor_history[sid, 0])
                if nsample > 0:
                    rows = np.tile(np.asarray(value, dtype=float), (nsample, 1))
                    mujoco.mj_initSensorHistory(m, d, sid, None, rows, 0.0)

    def step(self, command: FloatArray) -> None:
        """Advance one control period holding a physical command.

        Args:
            command: (n, 3) at the ``thrust_vector`` (N), ``acceleration`` (m/s^2) or
                ``velocity`` (m/s) levels, (n, 4) rotor thrusts (N) at ``rotor``.
        """
        self._command[:] = command
        self.saturated[:] = False
        d = self.data
        onboard.run_substeps(
            self.model._address, d._address, self.n_substeps, self._level_code,
            self.fidelity == "rigid_body", self._command, self.bias_force, self._params,
            self._mixer_inv, self._adr, d.qpos, d.qvel, d.ctrl, self._observer,
            self.timestep, self.cfg.physics.gravity, self.saturated, d.sensordata,
            self.layout.quad_sensors,
        )

    def set_external_forces(
        self, quad_forces: FloatArray | None = None, load_force: FloatArray | None = None,
        load_torque: FloatArray | None = None,
    ) -> None:
        """Apply constant world-frame forces (N) at the quadrotors' and load's centres.

        ``load_torque`` (N m, world frame) is a torque on the load (a rigid one).
        """
        xfrc = self.data.xfrc_applied
        if quad_forces is not None:
            xfrc[self._quad_body, :3] = quad_forces
        if load_force is not None:
            xfrc[self._load_body, :3] = load_force
        if load_torque is not None:
            xfrc[self._load_body, 3:] = load_torque

    # ------------------------------------------------------------------ accessors
    def physical_state(self) -> dict[str, FloatArray]:
        """The true state, SI units, world frame: what controllers measure, before noise.

        Keys: ``time``, ``quad_pos`` (n, 3), ``quad_vel`` (n, 3), ``quad_quat`` (n, 4,
        w x y z), ``quad_omega`` (n, 3, body frame), ``thrust`` (n, 3, world frame),
        ``load_pos``, ``load_vel``, ``load_quat``, ``load_omega`` (body frame),
        ``cable_tension`` (m,). Every array is a fresh copy.
        """
        d, lay = self.data, self.layout
        state_row.read_true_state(
            d.time, d.qpos, d.qvel, d.sensordata, d.actuator_force, d.xmat.reshape(-1),
            lay.rigid, lay.adr, lay.quad_body, lay.quad_origin, lay.load_adr,
            lay.tension_adr, self._row, lay.quad_sensors,
        )
        return state_row.split_row(self._row, self.n, self.m)

    def wall_report(self) -> dict[str, float | bool]:
        """Contact, clearance (m) and passage of the walls now (:class:`WallMonitor`).

        Raises:
            ValueError: if the scene has no walls (``config.walls`` unset).
        """
        if self.walls is None:
            raise ValueError("this scene has no walls: set config.walls (scenario "
                             "flycrane/fly-through)")
        return self.walls.report(self.model, self.data)

    def measured_state(self) -> dict[str, FloatArray]:
        """What the mocap sensors report (sampled, delayed; no noise).

        The pose and velocity keys of :meth:`physical_state`.
        """
        state_row.read_measured_state(
            self.data.time, self.data.sensordata, self.layout.meas_idx, self.m, self._row
        )
        return state_row.split_row(self._row, self.n, self.m, state_row.MEASURED_KEYS)
