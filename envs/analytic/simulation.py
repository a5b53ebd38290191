"""The analytic simulation object: a cable system's taut-cable model, no MuJoCo scene.

:class:`AnalyticSimulation` has the accessors of
:class:`~multilift.envs.sim.simulation.CableSimulation` that the env and its step kernel
use (``reset``, ``physical_state``, external forces, the onboard loops' arrays), over one
state vector (:mod:`multilift.envs.analytic.dynamics`) instead of an MjData. The step
kernel steps it (:func:`multilift.envs.analytic.period.run_period`); a batch points every
copy's vector at a row of one array.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from multilift.configs.schema import SystemConfig
from multilift.envs.analytic.dynamics import N_ATTITUDE, p_offsets, x_offsets
from multilift.envs.analytic.period import read_state, run_period, thrust_axis_quat
from multilift.envs.flight import control, shared_rows, state_row
from multilift.envs.flight.control import quadrotor_params
from multilift.envs.flight.rotors import mixer_matrix
from multilift.envs.flight.state_row import StateLayout

FloatArray = NDArray[np.float64]


def constants(cfg: SystemConfig, attitude_lag: bool = False) -> FloatArray:
    """The constants vector of a config (see :mod:`multilift.envs.analytic.dynamics`)."""
    n, m = cfg.n_quadrotors, cfg.m_cables
    (_, p_g, p_wc, p_ml, p_il, p_mq, p_len, p_anc, p_cq, p_r, p_lr, p_lt, p_lag, p_jq,
     p_mix, size) = p_offsets(n, m)
    p = np.zeros(size)
    p[0] = 1.0 if cfg.load_dof == 6 else 0.0
    p[p_g], p[p_wc] = cfg.physics.gravity, 1.0 / cfg.physics.cable_timeconst
    p[p_ml], p[p_il: p_il + 3] = cfg.load.mass, cfg.load.inertia
    p[p_mq: p_mq + n] = cfg.quadrotor.mass
    p[p_len: p_len + m] = [c.length for c in cfg.cables]
    p[p_anc: p_anc + 3 * m] = np.ravel([c.anchor for c in cfg.cables])
    p[p_cq: p_cq + m] = [c.quadrotor for c in cfg.cables]
    p[p_r], p[p_lr] = cfg.quadrotor.radius, cfg.load.radius
    p[p_lt] = cfg.load.thickness
    p[p_lag] = 1.0 if attitude_lag else 0.0
    p[p_jq: p_jq + 3] = cfg.quadrotor.inertia
    p[p_mix: p_mix + 16] = np.ravel(mixer_matrix(cfg.quadrotor))
    return p


class AnalyticSimulation:
    """Taut-cable simulation of n point-mass quadrotors, m cables and a load.

    Args:
        cfg: The system config (the same one that builds the MuJoCo scene).
        quad_positions: Initial quadrotor positions (n, 3), m.
        load_position: Initial load position (3,), m.
        load_quat: Initial load orientation (4,), w x y z.
        action_level: ``thrust_vector``, ``acceleration`` or ``velocity`` (quadrotors have
            no rotors here).
        control_rate_hz: Rate of control periods; must divide the physics rate.
        attitude_lag: Each quadrotor turns as a rigid body under its four rotors, which
            the onboard attitude loop of ``rigid_body`` drives through the same mixer and
            rotor limits (:mod:`~multilift.envs.analytic.dynamics`); False: the thrust
            vector acts at once, as ``ideal_thrust`` has it.
    """

    fidelity = "analytic"

    def __init__(self, cfg: SystemConfig, quad_positions: FloatArray, load_position: FloatArray,
                 load_quat: FloatArray, action_level: str = "thrust_vector",
                 control_rate_hz: float = 100.0, attitude_lag: bool = False) -> None:
        if action_level not in control.LEVEL_CODE or action_level == "rotor":
            raise ValueError(f"action_level={action_level!r} with fidelity='analytic' must be "
                             "one of ('thrust_vector', 'acceleration', 'velocity')")
        if not (np.isfinite(control_rate_hz) and control_rate_hz > 0):
            raise ValueError(f"control_rate_hz={control_rate_hz} must be a positive rate (Hz) "
                             f"dividing physics.rate_hz={cfg.physics.rate_hz}")
        ratio = cfg.physics.rate_hz / control_rate_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"control_rate_hz={control_rate_hz} must divide physics.rate_hz="
                f"{cfg.physics.rate_hz} (allowed: {cfg.physics.rate_hz}/k for integer k >= 1)")
        self.cfg = cfg
        self.action_level = action_level
        self.n_substeps = int(round(ratio))
        self.n, self.m = n, m = cfg.n_quadrotors, cfg.m_cables
        self._level_code = control.LEVEL_CODE[action_level]
        self._params = quadrotor_params(cfg.quadrotor, n)
        self._mixer_inv = np.linalg.inv(mixer_matrix(cfg.quadrotor))
        self.attitude_lag = bool(attitude_lag)
        self.constants = constants(cfg, self.attitude_lag)
        off = x_offsets(n, m)
        #: The state vector (the step kernel binds it to a row of its own array).
        self.x = np.zeros(off[-1])
        attitude = off[12] + N_ATTITUDE * np.arange(n)
        adr = np.stack([attitude, off[2] + 3 * np.arange(n),
                        attitude + 7 if self.attitude_lag else off[7] + 3 * np.arange(n)],
                       axis=1).astype(np.int64)
        zeros_n = np.zeros(n, dtype=np.int64)
        self.layout = StateLayout(
            n=n, m=m, rigid=False, adr=adr, quad_body=zeros_n, quad_origin=np.zeros((n, 3)),
            load_adr=np.zeros(2, dtype=np.int64), tension_adr=np.zeros(m, dtype=np.int64),
            meas_idx=np.zeros((n + 1, 13), dtype=np.int64),
            crash_adr=np.zeros(n + n * (n - 1) // 2 + 1, dtype=np.int64),
            quad_sensors=np.full((n, 4), -1, dtype=np.int64))
        self._observer = np.zeros((n, 9))
        self._command = np.zeros((n, 3))
        self.bias_force = np.zeros((n, 3))
        self.saturated = np.zeros(n, dtype=np.bool_)
        self._row = np.zeros(self.layout.row_size)
        self._initial = (np.asarray(quad_positions, dtype=float).copy(),
                         np.asarray(load_position, dtype=float).copy(),
                         np.asarray(load_quat, dtype=float).copy())
        self.reset()

    @property
    def timestep(self) -> float:
        """Physics timestep (s)."""
        return 1.0 / self.cfg.physics.rate_hz

    @property
    def dt(self) -> float:
        """Control period (s)."""
        return self.timestep * self.n_substeps

    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return float(self.x[0])

    @property
    def last_command(self) -> FloatArray:
        """The physical command held during the last period (n, 3)."""
        return self._command.copy()

    #: The arrays shared with the step kernel: its name -> this simulation's attribute
    #: (:attr:`CableSimulation.KERNEL_ROWS` and the state vector).
    KERNEL_ROWS = {"command": "_command", "bias": "bias_force", "observer": "_observer",
                   "saturated": "saturated", "analytic_x": "x"}

    def kernel_rows(self) -> dict[str, NDArray[np.generic]]:
        """The per-copy arrays the step kernel steps, by its names (:data:`KERNEL_ROWS`).

        As :meth:`CableSimulation.kernel_rows`, and ``analytic_x``: the state vector.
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

        As :meth:`CableSimulation.reset`; ``quad_quats`` and ``rotor_thrusts`` do not apply.
        ``external_forces`` (n, 3), N, starts the momentum observers at that estimate and
        each quadrotor's applied thrust at m g e_z - external_forces (it was hovering),
        else at m g e_z; with the attitude lag, each quadrotor at the zero-yaw attitude of
        that thrust, at rest, its four rotors at a quarter of it each (within their
        limits).
        """
        n, m, x = self.n, self.m, self.x
        off = x_offsets(n, m)
        qp, lp, lq = self._initial
        x[:] = 0.0
        x[off[1]: off[1] + 3 * n] = np.ravel(qp if quad_positions is None else quad_positions)
        x[off[3]: off[3] + 3] = lp if load_position is None else load_position
        x[off[5]: off[5] + 4] = lq if load_quat is None else load_quat
        if quad_velocities is not None:
            x[off[2]: off[2] + 3 * n] = np.ravel(quad_velocities)
        if load_velocity is not None:
            x[off[4]: off[4] + 3] = load_velocity
        weight = np.array([0.0, 0.0, self.cfg.quadrotor.mass * self.cfg.physics.gravity])
        pull = np.zeros((n, 3)) if external_forces is None else np.asarray(external_forces)
        thrust = weight - pull
        x[off[7]: off[7] + 3 * n] = np.ravel(thrust)
        if self.attitude_lag:
            quad = self.cfg.quadrotor
            attitude = x[off[12]: off[12] + N_ATTITUDE * n].reshape(n, N_ATTITUDE)
            for i in range(n):
                thrust_axis_quat(thrust[i, 0], thrust[i, 1], thrust[i, 2], attitude[i], 0)
            attitude[:, 7:] = np.clip(np.linalg.norm(thrust, axis=1, keepdims=True) / 4.0,
                                      quad.min_thrust / 4.0, quad.max_thrust / 4.0)
        self.bias_force[:] = 0.0
        self.saturated[:] = False
        self._observer[:] = 0.0
        self._observer[:, 0:3] = self.cfg.quadrotor.mass * x[off[2]: off[2] + 3 * n].reshape(n, 3)
        k_obs = self.cfg.quadrotor.observer_gain
        if external_forces is not None and k_obs > 0:  # as CableSimulation.reset
            self._observer[:, 6:9] = external_forces
            self._observer[:, 3:6] = -np.asarray(external_forces) / k_obs
        self.forward()

    def forward(self) -> None:
        """Solve the tensions of the present state (as ``mj_forward`` fills the sensors)."""
        run_period(self.x, self.constants, self.n, self.m, 0, self._level_code, self._command,
                   self.bias_force, self._params, self._mixer_inv, self.layout.adr,
                   self._observer, self.timestep, self.cfg.physics.gravity, self.saturated)

    def set_external_forces(
        self, quad_forces: FloatArray | None = None, load_force: FloatArray | None = None,
        load_torque: FloatArray | None = None,
    ) -> None:
        """Apply constant world-frame forces (N) at the quadrotors' and load's centres.

        ``load_torque`` (N m, world frame) is a torque on the load (a rigid one).
        """
        off = x_offsets(self.n, self.m)
        if quad_forces is not None:
            self.x[off[9]: off[9] + 3 * self.n] = np.ravel(quad_forces)
        if load_force is not None:
            self.x[off[10]: off[10] + 3] = load_force
        if load_torque is not None:
            self.x[off[11]: off[11] + 3] = load_torque

    def physical_state(self) -> dict[str, FloatArray]:
        """The true state, SI units, world frame (the keys of ``CableSimulation``'s).

        ``quad_quat`` is the zero-yaw attitude of each thrust vector, ``quad_omega`` 0;
        ``load_quat`` stays (1, 0, 0, 0) and ``load_omega`` 0 for a point-mass load.
        """
        read_state(self.x, self.constants, self.n, self.m, self._row)
        return state_row.split_row(self._row, self.n, self.m)
