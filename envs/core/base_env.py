"""Shared Gymnasium env over a :class:`~multilift.envs.sim.simulation.CableSimulation`.

A system env (ACTS, Fly-Crane, FPR) subclasses :class:`CableTeamEnv` and supplies its
coordinates through a few hooks: the home configuration, the positions a configuration
puts the bodies at, and the coordinates of a measured state (through the nominal model).
A system that is not a cable team (the FPR's legs) also replaces its config loader, its
true model and its simulation class (:meth:`_load_config`, :meth:`_truth_model`,
:attr:`simulation_class`) and the trim (:meth:`_static_thrusts`). ``fidelity="analytic"``
swaps the MuJoCo simulation for :class:`~multilift.envs.analytic.simulation.AnalyticSimulation`
(cable teams only). Everything else — scenario, action mapping, noise, reward terms,
termination, ``info``, rendering — lives here once.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from multilift.configs.schema import SystemConfig, load_system_config, with_cable_length
from multilift.envs.analytic.simulation import AnalyticSimulation
from multilift.envs.core import step_kernel as sk
from multilift.envs.core.action_map import ACTION_LEVELS, ActionMap
from multilift.envs.core.arguments import (
    check_bool,
    check_choice,
    check_number,
    check_render_size,
    check_weights,
)
from multilift.envs.core.faults import FaultSchedule
from multilift.envs.core.randomization import draw_disturbance, draw_physical
from multilift.envs.core.scenario import ScenarioConfig, load_scenario
from multilift.envs.core.task_terms import (
    DEFAULT_REWARD_WEIGHTS,
    DEFAULT_REWARD_WIDTHS,
    observation_scaling,
    termination_reason,
)
from multilift.envs.core.trajectories import make_trajectory
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.reference import Reference
from multilift.envs.models.rotations import quats_to_rots
from multilift.envs.sim import readout
from multilift.envs.sim.simulation import CableSimulation, ContactEvents
from multilift.envs.sim.view import SceneView

FloatArray = NDArray[np.float64]

def trim_quaternion(direction: FloatArray) -> FloatArray:
    """Quaternion (w x y z) with zero yaw whose body z axis points along ``direction``."""
    b3 = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    b2 = np.array([0.0, b3[2], -b3[1]])
    b2 /= np.linalg.norm(b2)
    b1 = np.cross(b2, b3)
    import mujoco

    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.stack([b1, b2, b3], axis=1).reshape(-1))
    return quat


class CableTeamEnv(gym.Env):
    """Base Gymnasium env of a quadrotor team carrying a load on cables.

    Subclasses document Description, Observation, Action, Rewards, Starting State,
    Episode End and Arguments for their system.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 30}

    #: Shipped config and scenario family name.
    system: str = ""
    #: Which controller coordinates are angles (rad inside, deg in configs).
    angle_mask: FloatArray = np.zeros(0, dtype=bool)
    #: Names of the controller coordinates, for plots.
    coordinate_names: tuple[str, ...] = ()
    #: Default action level.
    default_action_level: str = "thrust_vector"

    def __init__(
        self,
        config: str | Mapping[str, Any] | SystemConfig | None = None,
        scenario: str | Mapping[str, Any] | ScenarioConfig | None = None,
        action_level: str | None = None,
        fidelity: str = "rigid_body",
        control_rate_hz: float | None = None,
        payload_mass: float | None = None,
        cable_length: float | None = None,
        reward_weights: Mapping[str, float] | None = None,
        reward_widths: Mapping[str, float] | None = None,
        action_scale: float = 1.0,
        integral_time_constant_s: float | None = None,
        compute_capacity_margin: bool = False,
        observe_capacity_margin: bool = False,
        attitude_lag: bool = False,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 640),
    ) -> None:
        super().__init__()
        check_choice("fidelity", fidelity, sk.FIDELITIES)
        check_choice("render_mode", render_mode, self.metadata["render_modes"], allow_none=True)
        check_choice("action_level", action_level, tuple(ACTION_LEVELS), allow_none=True)
        control_rate_hz = check_number("control_rate_hz", control_rate_hz)
        payload_mass = check_number("payload_mass", payload_mass)
        cable_length = check_number("cable_length", cable_length)
        self.scenario = load_scenario(scenario, self.system)
        mass = payload_mass if payload_mass is not None else self.scenario.payload_mass
        cfg = self._load_config(config, mass, cable_length)
        self.config = cfg
        self.truth = self._truth_model(cfg)
        rate = control_rate_hz if control_rate_hz is not None else self.scenario.control_rate_hz
        self.action_level = action_level or self.default_action_level
        self.fidelity = fidelity
        self._reward_weights = check_weights(reward_weights, DEFAULT_REWARD_WEIGHTS,
                                                 "reward_weights", allow_zero=True)
        self._reward_widths = check_weights(reward_widths, DEFAULT_REWARD_WIDTHS,
                                                "reward_widths", allow_zero=False)
        self.integral_time_constant_s = check_number("integral_time_constant_s",
                                                     integral_time_constant_s)
        self.compute_capacity_margin = check_bool("compute_capacity_margin",
                                                  compute_capacity_margin)
        self.observe_capacity_margin = check_bool("observe_capacity_margin",
                                                  observe_capacity_margin)
        self._check_margin_options()
        self.attitude_lag = check_bool("attitude_lag", attitude_lag)
        if self.attitude_lag and fidelity != "analytic":
            raise ValueError("attitude_lag=True is for fidelity='analytic' (rigid_body "
                             "quadrotors have their attitude loop, ideal_thrust none)")
        self.max_tracking_error = self.scenario.task.max_position_error_m
        self.home = self._home_coordinates(cfg)
        self.trajectory = make_trajectory(self.scenario.task, self.home, self.angle_mask)
        quad_pos, load_pos, load_quat = self._positions_from_coordinates(self.home, cfg)
        meas = self.scenario.measurement
        if fidelity == "analytic":
            self._check_analytic(render_mode)
            self.sim: CableSimulation | AnalyticSimulation = AnalyticSimulation(
                cfg, quad_pos, load_pos, load_quat, action_level=self.action_level,
                control_rate_hz=rate, attitude_lag=self.attitude_lag)
        else:
            self.sim = self.simulation_class(
                cfg, quad_pos, load_pos, load_quat, fidelity=fidelity,
                action_level=self.action_level, control_rate_hz=rate,
                meas_rate_hz=meas.rate_hz, meas_latency_s=meas.latency_s,
            )
        self.action_map = ActionMap(self.action_level, cfg.quadrotor, cfg.n_quadrotors,
                                    trim_thrust=self._static_thrusts(quad_pos, load_pos,
                                                                     load_quat),
                                    action_scale=action_scale)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.action_map.size,), np.float32)
        _, low, high = self.observation_scaling()
        self.observation_space = gym.spaces.Box(low.astype(np.float32), high.astype(np.float32),
                                                dtype=np.float32)
        self.render_mode = render_mode
        self._view = None
        if fidelity != "analytic":
            self._render_size = check_render_size(render_size, (
                int(self.sim.model.vis.global_.offheight),
                int(self.sim.model.vis.global_.offwidth)))
            self._view = SceneView(self.sim, render_mode, self._render_size)
        self._disturbance_on = False
        self.faults = FaultSchedule(self)  # agent faults of the scenario (motor gears)
        self._constant_reference = bool(getattr(self.trajectory, "constant", False))
        self._timestep = self.sim.timestep
        meas = self.scenario.measurement
        self._noise_amplitude = np.array([meas.position_noise_m, meas.velocity_noise_m_s,
                                          np.deg2rad(meas.angle_noise_deg)])
        rnd = self.scenario.randomization
        if rnd.motor_time_constant_scale != (1.0, 1.0) and cfg.quadrotor.motor_time_constant <= 0:
            raise ValueError("scenario.randomization.motor_time_constant_scale needs "
                             "quadrotor.motor_time_constant > 0 (rotors without lag)")
        self.attach_kernel(sk.StepKernel([self]), 0)

    def _check_analytic(self, render_mode: str | None) -> None:
        """Refuse what the analytic backend does not model (it has no MuJoCo scene)."""
        meas, why = self.scenario.measurement, None
        if self.simulation_class is not CableSimulation:
            why = f"the {self.system} (a kinematic tree, not cables)"
        elif meas.rate_hz is not None or meas.latency_s > 0:
            why = "scenario.measurement.rate_hz and latency_s (mocap sensors)"
        elif self.scenario.randomization.active:
            why = "scenario.randomization (per-copy MjModel parameters)"
        elif render_mode is not None:
            why = f"render_mode={render_mode!r} (a MuJoCo scene)"
        if why is not None:
            raise ValueError(f"fidelity='analytic' does not model {why}: use fidelity="
                             "'rigid_body' or 'ideal_thrust'")

    # ------------------------------------------------------------------ hooks
    #: The simulation class (the FPR's tree has its own).
    simulation_class: type[CableSimulation] = CableSimulation

    def _load_config(self, config: Any, payload_mass: float | None,
                     cable_length: float | None) -> Any:
        """The system config of the ``config`` argument, with the overrides.

        The scenario's ``system_config``, then the payload mass and cable length.
        """
        cfg = load_system_config(self.system, config, **self.scenario.system_config)
        if payload_mass is not None and payload_mass != cfg.load.mass:
            try:
                cfg = load_system_config(self.system, cfg, load={"mass": float(payload_mass)})
            except ValueError as err:
                raise ValueError(f"payload_mass={payload_mass!r}: {err}") from None
        if cable_length is not None:
            cfg = with_cable_length(cfg, float(cable_length))
        return cfg

    def _truth_model(self, cfg: Any) -> Any:
        """The true system's model (n, m, d, statics; the capacity margin's model)."""
        return CableSystemModel.from_config(cfg)

    @abstractmethod
    def _home_coordinates(self, cfg: SystemConfig) -> FloatArray:
        """Controller coordinates of the config's home (SI, radians)."""

    @abstractmethod
    def _positions_from_coordinates(
        self, q: FloatArray, cfg: SystemConfig
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Quadrotor positions (n, 3), load position (3,) and quaternion (4,) of q."""

    @abstractmethod
    def coordinates(self, measurement: Mapping[str, FloatArray]) -> tuple[FloatArray, FloatArray]:
        """Controller coordinates and their rates of a measured state (batch dims allowed)."""

    @property
    def reward_weights(self) -> dict[str, float]:
        """The reward weights (a copy).

        The compiled step holds its own; set them with the constructor's ``reward_weights``.
        """
        return dict(self._reward_weights)

    @property
    def reward_widths(self) -> dict[str, float]:
        """The reward kernels' widths (a copy; set them with ``reward_widths``)."""
        return dict(self._reward_widths)

    def observation_scaling(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Per-entry scale of the observation and its bounds (low, high), after scaling.

        See :func:`multilift.envs.core.task_terms.observation_scaling`.
        """
        return observation_scaling(
            self.angle_mask, self.config, self.fidelity, self.max_tracking_error,
            integral=self.integral_time_constant_s is not None,
            capacity_margin=self.observe_capacity_margin)

    def __getstate__(self) -> dict[str, Any]:
        """Pickle and deep-copy without the step kernel (it holds raw addresses)."""
        state = self.__dict__.copy()
        kernel, row = state.pop("_kernel"), state.pop("_k")
        del state["_rows"]
        state["_kernel_rows"] = {name: getattr(kernel, name)[row].copy()
                                 for name in sk.ROW_ARRAYS}
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Rebuild the step kernel over this copy's own MjData, with the saved rows."""
        rows = state.pop("_kernel_rows")
        self.__dict__.update(state)
        kernel = sk.StepKernel([self])
        for name, value in rows.items():
            getattr(kernel, name)[0] = value
        self.attach_kernel(kernel, 0)

    def kernel_model_params(self) -> FloatArray:
        """The nominal model's constants the step kernel's coordinates need (6, 3)."""
        return np.zeros((6, 3))

    def attach_kernel(self, kernel: sk.StepKernel, row: int) -> None:
        """Step through ``kernel`` as its copy ``row`` (the batched env attaches its own)."""
        self._kernel, self._k = kernel, row
        self._rows = np.array([row], dtype=np.int64)
        n, m = self.truth.n, self.truth.m
        self.tension_slice = readout.key_slice(n, m, "cable_tension")  # in a state row
        self._thrust_slice = readout.key_slice(n, m, "thrust")

    # ------------------------------------------------------------------ Gymnasium API
    @property
    def model(self) -> Any:
        """The MuJoCo ``MjModel`` (none at ``fidelity="analytic"``: AttributeError)."""
        if self.fidelity == "analytic":
            raise AttributeError("fidelity='analytic' has no MuJoCo model; its state is "
                                 "physical_state()")
        return self.sim.model

    @property
    def data(self) -> Any:
        """The MuJoCo ``MjData`` (none at ``fidelity="analytic"``: AttributeError)."""
        if self.fidelity == "analytic":
            raise AttributeError("fidelity='analytic' has no MuJoCo data; its state is "
                                 "physical_state()")
        return self.sim.data

    @property
    def dt(self) -> float:
        """Control period (s)."""
        return self.sim.dt

    def nominal_config(self) -> SystemConfig:
        """The config of the controller's nominal model: truth with the scenario's errors."""
        err = self.scenario.model_error
        cfg = self.config
        data = cfg.model_dump()
        data["load"]["mass"] = cfg.load.mass * err.payload_mass_scale
        data["quadrotor"]["mass"] = cfg.quadrotor.mass * err.quad_mass_scale
        for cable in data["cables"]:
            cable["length"] *= err.cable_length_scale
        return SystemConfig.model_validate(data)

    def physical_state(self) -> dict[str, FloatArray]:
        """True state in SI units, world frame (the keys users script against).

        See :meth:`CableSimulation.physical_state`.
        """
        return self.sim.physical_state()

    def measurement(self) -> dict[str, FloatArray]:
        """What a controller measures now (mocap rate, latency and noise applied).

        The pose and velocity keys of :meth:`physical_state`, fresh copies.
        """
        return readout.split_row(self._kernel.meas[self._k], self.truth.n, self.truth.m,
                                 readout.MEASURED_KEYS)

    def reference(self) -> Reference:
        """The reference at the present time."""
        kern, e = self._kernel, self._k
        ref = kern.ref[e]
        return Reference(float(kern.state[e, 0]), ref[0].copy(), ref[1].copy(), ref[2].copy())

    def true_coordinates(self) -> FloatArray:
        """Controller coordinates of the true state now (computed once per step)."""
        return self._kernel.coords[self._k, 2].copy()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode near the reference's start, at rest, in trim attitude."""
        super().reset(seed=seed)
        ref0 = self.trajectory(0.0)
        noise = self._initial_noise()
        q0 = ref0.pos + self.np_random.uniform(-noise, noise)
        geometry = self._draw_physical_scales()
        quad_pos, load_pos, load_quat = self._positions_from_coordinates(q0, geometry)
        thrust = self._static_thrusts(quad_pos, load_pos, load_quat)
        quats = (np.stack([trim_quaternion(f) for f in thrust])
                 if self.fidelity == "rigid_body" else None)
        weight = self.config.quadrotor.mass * self.config.physics.gravity
        self.sim.reset(quad_pos, load_pos, load_quat, quad_quats=quats,
                       rotor_thrusts=np.linalg.norm(thrust, axis=1) / 4.0,
                       external_forces=np.array([0.0, 0.0, weight]) - thrust)
        self._disturbance_on = False
        self._episode_disturbance = draw_disturbance(self.scenario.disturbance, self.np_random)
        self.faults.reset()
        self._ended = False
        kern, e = self._kernel, self._k
        kern.actions[e] = 0.0
        self._sense(ref0, n_substeps=0)
        return kern.obs[e].copy(), self._info(kern.scalars[e].tolist())

    @property
    def ideal_sensing(self) -> bool:
        """True when the scenario measures the true state (no rate, latency or noise)."""
        m = self.scenario.measurement
        return (m.rate_hz is None and m.latency_s == 0 and m.position_noise_m == 0
                and m.angle_noise_deg == 0 and m.velocity_noise_m_s == 0)

    def _sense(self, ref: Reference | None, n_substeps: int | None = None) -> int:
        """Run the kernel for this copy: step (or only read, ``n_substeps=0``) and sense.

        ``ref`` is the reference at the end of the period (``None``: keep the last one, for
        a constant trajectory). Returns the status.
        """
        kern, e = self._kernel, self._k
        if ref is not None:
            rows = kern.ref[e]
            rows[0], rows[1], rows[2] = ref.pos, ref.vel, ref.acc
        if not kern.ideal:
            self.draw_noise(kern.noise[e])
        status = kern.run(self._rows, n_substeps)
        if status == sk.STATUS_SINGULAR:
            raise ValueError(
                "the measured state has no coordinates (a vertical ACTS cable or a Fly-Crane "
                "quadrotor on the line of its anchors): the kinematic Jacobian is singular"
            )
        return status

    def draw_noise(self, out: FloatArray) -> None:
        """Draw one measurement's noise (n + 1, NOISE_WIDTH) from the env's generator."""
        self.np_random.random(out=out)
        out[:, 6:9] = self.np_random.standard_normal((out.shape[0], 3))

    def _initial_noise(self) -> FloatArray:
        task = self.scenario.task
        if task.initial_noise is not None:
            values = np.asarray(task.initial_noise, dtype=float)
            if values.shape != self.home.shape:
                raise ValueError(f"task.initial_noise needs {self.home.size} values")
            return np.where(self.angle_mask, np.deg2rad(values), values)
        return np.where(self.angle_mask, np.deg2rad(2.0), 0.02)

    def _static_thrusts(
        self, quad_pos: FloatArray, load_pos: FloatArray, load_quat: FloatArray
    ) -> FloatArray:
        """Thrust vectors (n, 3), N, that hold the configuration at rest (trim)."""
        rot = quats_to_rots(load_quat)
        u = self.truth.cable_directions(quad_pos, load_pos, rot)
        try:
            tensions = self.truth.static_tensions(u, rot)
        except ValueError:
            tensions = np.zeros(self.truth.m)
        return self.truth.thrust_vectors(tensions, u)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply one normalised action for one control period."""
        kern, e = self._kernel, self._k
        if self._ended:
            gym.logger.warn("step() called after the episode ended "
                            f"({self._termination}); call reset() first")
        if np.shape(action) != kern.actions.shape[1:]:
            raise ValueError(
                f"action shape {np.shape(action)} must be ({self.action_map.size},) for "
                f"{self.truth.n} quadrotors at action_level={self.action_level!r}"
            )
        kern.actions[e] = action
        if not self._disturbance_on:
            self._apply_disturbances()
        self.faults.apply()
        ref = None
        if not self._constant_reference:
            time = self.sim.time
            for _ in range(kern.n_substeps):  # the clock as MuJoCo advances it
                time += self._timestep
            ref = self.trajectory(time)
        if self._sense(ref) == sk.STATUS_BAD_ACTION:
            raise ValueError("action contains NaN or inf; allowed range is [-1, 1]")
        scalars = kern.scalars[e].tolist()
        info = self._info(scalars)
        if info["termination"] is not None:
            self._ended, self._termination = True, info["termination"]
        if self.render_mode == "human":
            self.render()
        return (kern.obs[e].copy(), scalars[sk.S_REWARD], scalars[sk.S_CRASHED] > 0,
                scalars[sk.S_TRUNCATED] > 0, info)

    def _draw_physical_scales(self) -> SystemConfig:
        """Draw this episode's physical parameters (``scenario.randomization``).

        Sets them in the simulation (its own MjModel) and the measurement-noise row of the
        kernel; returns the config whose geometry the episode starts from (the drawn
        cable lengths), the env's own config when they are not randomised.
        """
        rnd = self.scenario.randomization
        if not rnd.active:
            return self.config
        draw = draw_physical(rnd, self.np_random, self.truth.n)
        self.sim.set_physical_scales(
            payload_mass=draw.payload_mass, quad_mass=draw.quad_mass, thrust=draw.thrust,
            cable_length=draw.cable_length, motor_time_constant=draw.motor_time_constant)
        self._kernel.noise_amplitude[self._k] = self._noise_amplitude * draw.noise
        if draw.cable_length == 1.0:
            return self.config
        data = self.config.model_dump()
        for cable in data["cables"]:
            cable["length"] *= draw.cable_length
        return SystemConfig.model_validate(data)

    def _apply_disturbances(self) -> None:
        dist = self._episode_disturbance
        if self._disturbance_on or self.sim.time < dist.start_time_s - 1e-12:
            return
        self.sim.bias_force[:] = dist.low_level_force_n
        self.sim.set_external_forces(np.tile(dist.quad_force_n, (self.truth.n, 1)),
                                     dist.load_force_n, dist.load_torque_n_m)
        self._disturbance_on = True

    @property
    def episode_disturbance(self) -> dict[str, Any]:
        """The disturbance of the present episode (drawn at reset where randomised)."""
        return {key: value.copy() if isinstance(value, np.ndarray) else value
                for key, value in self._episode_disturbance._asdict().items()}

    # ------------------------------------------------------------------ info
    def tracking_errors(self) -> dict[str, float]:
        """True tracking errors now: load position (m) and coordinate angles (rad)."""
        scalars = self._kernel.scalars[self._k]
        return {"position_error_m": float(scalars[sk.S_POSITION_ERROR]),
                "angle_error_rad": float(scalars[sk.S_ANGLE_ERROR])}

    def _info(self, scalars: list[float]) -> dict[str, Any]:
        kern, e = self._kernel, self._k
        state = kern.state[e]
        clipped = scalars[sk.S_ACTION_CLIPPED] > 0
        info: dict[str, Any] = {
            "time": float(state[0]),
            "cable_tension": state[self.tension_slice].copy(),
            "thrust": state[self._thrust_slice].reshape(self.truth.n, 3).copy(),
            "saturated": clipped or scalars[sk.S_SATURATED] > 0,
            "saturated_per_quad": kern.saturated[e].copy(),
            "action_clipped": clipped,
            "contacts": ContactEvents(quad_quad=scalars[sk.S_QUAD_QUAD] > 0,
                                      quad_ground=scalars[sk.S_QUAD_GROUND] > 0,
                                      load_ground=scalars[sk.S_LOAD_GROUND] > 0),
            "position_error_m": scalars[sk.S_POSITION_ERROR],
            "angle_error_rad": scalars[sk.S_ANGLE_ERROR],
            "reward_alive": scalars[sk.S_REWARD_ALIVE],
            "reward_position": scalars[sk.S_REWARD_POSITION],
            "reward_position_coarse": scalars[sk.S_REWARD_POSITION_COARSE],
            "reward_angle": scalars[sk.S_REWARD_ANGLE],
            "reward_effort": scalars[sk.S_REWARD_EFFORT],
        }
        info["termination"] = termination_reason(scalars)
        if self.compute_capacity_margin:
            gamma = scalars[sk.S_CAPACITY_MARGIN]  # computed in the compiled step
            info["capacity_margin"] = self.capacity_margin() if np.isnan(gamma) else gamma
            info["reward_capacity_margin"] = scalars[sk.S_REWARD_CAPACITY_MARGIN]
        return info

    def _check_margin_options(self) -> None:
        """Refuse margin observations or rewards without the margin or the compiled method."""
        weight = self._reward_weights["capacity_margin"]
        if not (self.observe_capacity_margin or weight > 0):
            return
        if not self.compute_capacity_margin:
            raise ValueError("observe_capacity_margin=True and reward_weights['capacity_margin']"
                             " > 0 need compute_capacity_margin=True")
        if self.truth.coupled and self.truth.m != self.truth.d:
            raise ValueError("the capacity margin of coupled tensions with m != d (support-"
                             "function method) is not compiled: it cannot be observed or "
                             "rewarded")

    def capacity_margin(self, state: Mapping[str, FloatArray] | None = None) -> float:
        """Capacity margin gamma (N) of the true configuration, at the reference acceleration.

        Through the numpy API (the same compiled code as the step's
        ``info["capacity_margin"]``), for the present state or a given one.
        """
        from multilift.envs.models.wrench import system_capacity_margin

        if state is None:
            state = readout.split_row(self._kernel.state[self._k], self.truth.n, self.truth.m,
                                      ("quad_pos", "load_pos", "load_quat"))
        rot = quats_to_rots(state["load_quat"]) if self.truth.d == 6 else None
        return float(
            system_capacity_margin(
                self.truth, state["quad_pos"], state["load_pos"], load_rot=rot,
                load_acc=self._kernel.ref[self._k, 2, :3],
            )
        )

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        """Render a frame (``rgb_array``) or update the viewer (``human``)."""
        if self._view is None:
            raise RuntimeError("fidelity='analytic' has no MuJoCo scene to render")
        return self._view.render()

    def close(self) -> None:
        """Release the renderer and viewer."""
        if self._view is not None:
            self._view.close()
