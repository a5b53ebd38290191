"""The team env core: :class:`TeamEnv`, one Gymnasium env for every team system.

From spec to env, in three pieces (as dm_control splits physics and task):

- the system's :class:`~multilift.envs.core.system_spec.SystemSpec` (ids, config schema,
  coordinates, capabilities: which options it allows, refused otherwise);
- its physics, a :class:`~multilift.envs.core.physics.Physics`: the MuJoCo cable scene
  (:class:`~multilift.envs.sim.simulation.CableSimulation`), the FPR's MuJoCo tree
  (:attr:`simulation_class`) or, at ``fidelity="analytic"``, the taut-cable
  :class:`~multilift.envs.analytic.simulation.AnalyticSimulation`;
- its task, a :class:`~multilift.envs.core.team_task.TeamTask`: observation layout,
  reward weights and terms, termination.

A system env (ACTS, Fly-Crane, FPR, cable team) subclasses :class:`TeamEnv` and supplies
what differs: its coordinates (the home configuration, the positions a configuration puts
the bodies at, the coordinates of a measured state through the nominal model) and, for a
system that is not a cable team (the FPR's legs), its config loader, true model,
simulation class and trim (:meth:`_load_config`, :meth:`_truth_model`,
:attr:`simulation_class`, :meth:`_static_thrusts`). Everything else (scenario, action
mapping, noise, ``info``, rendering) lives here once: this module builds the env
(arguments, physics, task, spaces, step kernel) and holds its hooks and accessors;
:mod:`~multilift.envs.core.env_episode` its reset and the episode's draws, and
:mod:`~multilift.envs.core.env_step` its step and ``info``.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from multilift.configs.schema import (
    StrictModel,
    SystemConfig,
    load_system_config,
    with_cable_length,
)
from multilift.envs.analytic.simulation import AnalyticSimulation
from multilift.envs.core import kernel_layout as kl
from multilift.envs.core import step_kernel as sk
from multilift.envs.core.action_map import ACTION_LEVELS, ActionMap
from multilift.envs.core.arguments import (
    check_bool,
    check_choice,
    check_number,
    check_render_size,
)
from multilift.envs.core.env_episode import EpisodeMixin
from multilift.envs.core.env_step import StepMixin
from multilift.envs.core.faults import FaultSchedule
from multilift.envs.core.observation_layout import (
    CoordinateBlock,
    ObservationLayout,
    cable_team_layout,
)
from multilift.envs.core.physics import Physics
from multilift.envs.core.scenario import ScenarioConfig, load_scenario
from multilift.envs.core.system_spec import SystemSpec, get_spec
from multilift.envs.core.team_task import TeamTask
from multilift.envs.core.trajectories import make_trajectory
from multilift.envs.flight import state_row
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.reference import Reference
from multilift.envs.models.rotations import quats_to_rots
from multilift.envs.sim.simulation import CableSimulation
from multilift.envs.sim.view import SceneView

FloatArray = NDArray[np.float64]

class TeamEnv(EpisodeMixin, StepMixin, gym.Env):
    """Base Gymnasium env of a quadrotor team carrying a load (on cables or rigid legs).

    Subclasses document Description, Observation, Action, Rewards, Starting State,
    Episode End and Arguments for their system.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 30}
    observation_space: gym.spaces.Box  # both Boxes (the constructor sets them)
    action_space: gym.spaces.Box

    #: Shipped config and scenario family name.
    system: str = ""
    #: Which controller coordinates are angles (rad inside, deg in configs).
    angle_mask: NDArray[np.bool_] = np.zeros(0, dtype=bool)
    #: Names of the controller coordinates, for plots.
    coordinate_names: tuple[str, ...] = ()
    #: The controller coordinates as the observation's entries name them: the load's,
    #: then one block per quadrotor (:mod:`~multilift.envs.core.observation_layout`).
    observation_coordinates: tuple[CoordinateBlock, ...] = ()
    #: Default action level.
    default_action_level: str = "thrust_vector"

    def __init__(
        self,
        config: str | Mapping[str, Any] | StrictModel | None = None,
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
        observation_scale: Mapping[str, float] | None = None,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 640),
    ) -> None:
        super().__init__()
        check_choice("fidelity", fidelity, sk.FIDELITIES)
        if fidelity == "analytic":
            self.system_spec.require("analytic_backend")
        self.compute_capacity_margin = check_bool("compute_capacity_margin",
                                                  compute_capacity_margin)
        if self.compute_capacity_margin:
            self.system_spec.require("capacity_margin")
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
        self.integral_time_constant_s = check_number("integral_time_constant_s",
                                                     integral_time_constant_s)
        self.observe_capacity_margin = check_bool("observe_capacity_margin",
                                                  observe_capacity_margin)
        reference = self.scenario.task
        #: What the env observes, rewards and ends on (:class:`TeamTask`).
        self.task = TeamTask.from_arguments(
            self._observation_layout(reference.max_position_error_m).rescaled(
                observation_scale), reward_weights,
            reward_widths, reference.max_position_error_m, reference.duration_s,
            self.observe_capacity_margin)
        self.task.check_margin(self.compute_capacity_margin, self.truth)
        self.attitude_lag = check_bool("attitude_lag", attitude_lag)
        if self.attitude_lag and fidelity != "analytic":
            raise ValueError("attitude_lag=True is for fidelity='analytic' (rigid_body "
                             "quadrotors have their attitude loop, ideal_thrust none)")
        #: The scene has walls: ``info`` reports contact and clearance with them.
        self.walls_on = getattr(cfg, "walls", None) is not None  # (the FPR's config has none)
        self.home = self._home_coordinates(cfg)
        self.trajectory = make_trajectory(self.scenario.task, self.home, self.angle_mask)
        quad_pos, load_pos, load_quat = self._positions_from_coordinates(self.home, cfg)
        meas = self.scenario.measurement
        if fidelity == "analytic":
            self._check_analytic(render_mode)
            self.sim: Physics = AnalyticSimulation(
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
        _, low, high = self.task.scaling()
        self.observation_space = gym.spaces.Box(low.astype(np.float32), high.astype(np.float32),
                                                dtype=np.float32)
        self.render_mode = render_mode
        self._view = None
        if fidelity != "analytic":
            assert isinstance(self.sim, CableSimulation)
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
        if meas.rate_hz is not None or meas.latency_s > 0:
            why = "scenario.measurement.rate_hz and latency_s (mocap sensors)"
        elif self.scenario.randomization.active:
            why = "scenario.randomization (per-copy MjModel parameters)"
        elif render_mode is not None:
            why = f"render_mode={render_mode!r} (a MuJoCo scene)"
        elif self.walls_on:
            why = "config.walls (obstacles with contact, scenario flycrane/fly-through)"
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
        """The reward weights (a copy of the task's).

        The compiled step holds its own; set them with the constructor's ``reward_weights``.
        """
        return dict(self.task.reward_weights)

    @property
    def reward_widths(self) -> dict[str, float]:
        """The reward kernels' widths (a copy; set them with ``reward_widths``)."""
        return dict(self.task.reward_widths)

    def observation_layout(self) -> ObservationLayout:
        """The observation's named entries (size, scale, bound, unit, owner), in order."""
        return self.task.layout

    def _observation_layout(self, max_tracking_error: float) -> ObservationLayout:
        """The task's observation layout, from the system's coordinates and the arguments.

        See :func:`~multilift.envs.core.observation_layout.cable_team_layout`.

        Raises:
            ValueError: The system's :attr:`observation_coordinates` do not make its
                :attr:`angle_mask` (which coordinates are angles).
        """
        n = self.config.n_quadrotors
        angles = [np.full(b.width * (n if b.owner == "quadrotor" else 1), b.unit == "rad")
                  for b in self.observation_coordinates]
        if not np.array_equal(np.concatenate(angles or [np.zeros(0, bool)]), self.angle_mask):
            raise ValueError(f"{type(self).__name__}.observation_coordinates "
                             f"{self.observation_coordinates} do not make its angle_mask "
                             f"{self.angle_mask.tolist()} (declare the load's coordinates, "
                             "then each quadrotor's, as CoordinateBlocks)")
        return cable_team_layout(
            self.observation_coordinates, self.config, sk.has_thrust_axes(self.fidelity),
            max_tracking_error, self._observation_reach(),
            integral=self.integral_time_constant_s is not None,
            capacity_margin=self.observe_capacity_margin)

    def _observation_reach(self) -> float:
        """Longest distance from the load's centre to a quadrotor (m): cable plus anchor."""
        return max(c.length + float(np.linalg.norm(c.anchor)) for c in self.config.cables)

    def observation_scaling(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Per-value scale of the observation and its bounds (low, high), after scaling.

        From the task's layout (:meth:`ObservationLayout.scaling`).
        """
        return self.task.scaling()

    def describe_observation(self) -> str:
        """The observation's entries as a text table (the docstring's Observation Space)."""
        return self.task.layout.describe()

    def __getstate__(self) -> dict[str, Any]:
        """Pickle and deep-copy without the step kernel (it holds raw addresses)."""
        state = self.__dict__.copy()
        kernel, row = state.pop("_kernel"), state.pop("_k")
        del state["_rows"]
        state["_kernel_rows"] = {name: getattr(kernel, name)[row].copy()
                                 for name in kl.ROW_ARRAYS}
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Rebuild the step kernel over this copy's own MjData, with the saved rows."""
        rows = state.pop("_kernel_rows")
        self.__dict__.update(state)
        kernel = sk.StepKernel([self])
        for name, value in rows.items():
            getattr(kernel, name)[0] = value
        self.attach_kernel(kernel, 0)

    def copy_config(self) -> Any:
        """The resolved ``config`` argument a batch builds its other copies with."""
        return self.config

    @property
    def system_spec(self) -> SystemSpec:
        """The system's description: ids, coordinates, capabilities (:mod:`~.system_spec`)."""
        return get_spec(self.system)

    @property
    def coordinate_system(self) -> str | None:
        """The closed form (of ``system_spec.COORDINATE_FORMS``) of this env's coordinates.

        The system's own by default; a cable team names the point load's or the plate's.
        """
        return self.system_spec.coordinates

    def kernel_model_params(self) -> FloatArray:
        """The nominal model's constants the step kernel's coordinates need.

        Shape (:func:`~multilift.envs.core.kernel_layout.model_param_rows` (n), 3).
        """
        return np.zeros((kl.model_param_rows(self.config.n_quadrotors), 3))

    def attach_kernel(self, kernel: sk.StepKernel, row: int) -> None:
        """Step through ``kernel`` as its copy ``row`` (the batched env attaches its own)."""
        self._kernel, self._k = kernel, row
        self._rows = np.array([row], dtype=np.int64)
        n, m = self.truth.n, self.truth.m
        self.tension_slice = state_row.key_slice(n, m, "cable_tension")  # in a state row
        self._thrust_slice = state_row.key_slice(n, m, "thrust")

    # ------------------------------------------------------------------ Gymnasium API
    @property
    def model(self) -> Any:
        """The MuJoCo ``MjModel`` (none at ``fidelity="analytic"``: AttributeError)."""
        if self.fidelity == "analytic":
            raise AttributeError("fidelity='analytic' has no MuJoCo model; its state is "
                                 "physical_state()")
        assert isinstance(self.sim, CableSimulation)
        return self.sim.model

    @property
    def data(self) -> Any:
        """The MuJoCo ``MjData`` (none at ``fidelity="analytic"``: AttributeError)."""
        if self.fidelity == "analytic":
            raise AttributeError("fidelity='analytic' has no MuJoCo data; its state is "
                                 "physical_state()")
        assert isinstance(self.sim, CableSimulation)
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
        return state_row.split_row(self._kernel.meas[self._k], self.truth.n, self.truth.m,
                                   state_row.MEASURED_KEYS)

    def reference(self) -> Reference:
        """The reference at the present time."""
        kern, e = self._kernel, self._k
        ref = kern.ref[e]
        return Reference(float(kern.state[e, 0]), ref[0].copy(), ref[1].copy(), ref[2].copy())

    def true_coordinates(self) -> FloatArray:
        """Controller coordinates of the true state now (computed once per step)."""
        return self._kernel.coords[self._k, 2].copy()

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
