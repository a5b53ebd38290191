"""Scenarios: what the papers test, declared in config.

A scenario is the task (reference to follow), the control rate, the sensing (mocap
rate, latency, noise), the model error the controller's nominal model carries, and
disturbances. Scenarios are shipped in ``configs/scenarios/<system>.yaml`` and named
``system/name`` (``acts/trig-50hz-noise``). Coordinates in task configs follow the
system's controller coordinates, in metres and degrees (ACTS: x_p then phi_i, theta_i;
Fly-Crane: p_L, eta_L, alpha).
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import cache
from importlib import resources
from typing import Any, Literal

import yaml
from pydantic import Field, ValidationError, model_validator

from multilift.configs.files import deep_merge, validation_error_to_value_error
from multilift.configs.schema import StrictModel

Vector = tuple[float, ...]


class TaskConfig(StrictModel):
    """The reference to follow, in the system's coordinates (m and deg).

    Attributes:
        kind: ``hover`` (hold ``center``), ``trigonometric``
            (center + amplitude sin(2 pi f t + phase)), ``quintic`` (rest-to-rest
            5th-order spline from ``center`` to ``goal`` over ``move_time_s`` starting at
            ``start_time_s``) or ``waypoints`` (quintic legs through ``waypoints``).
        duration_s: Episode length (s); the env truncates when it is reached.
        center: Reference centre or start; ``None`` for the system's home.
        amplitude: Trigonometric amplitudes (same length as the coordinates).
        frequency_hz: Trigonometric frequencies (Hz).
        phase_deg: Trigonometric phases (deg).
        ramp_time_s: Trigonometric: the amplitudes grow from 0 to their full values over
            this time (s) by the quintic blend, so the reference starts at rest at
            ``center``; 0 starts at full amplitude.
        goal: Quintic goal.
        waypoints: Successive goals of the ``waypoints`` task.
        move_time_s: Duration of each quintic leg (s).
        start_time_s: Hold time before the first leg (s).
        initial_noise: Half-width of the uniform perturbation of the initial
            configuration around the reference start, per coordinate (m and deg);
            ``None`` for the system's default.
        max_position_error_m: Load distance from the reference (m) beyond which the
            episode ends (``info["termination"] == "tracking_error"``).
    """

    kind: Literal["hover", "trigonometric", "quintic", "waypoints"] = "hover"
    duration_s: float = Field(10.0, gt=0)
    center: Vector | None = None
    amplitude: Vector | None = None
    frequency_hz: Vector | None = None
    phase_deg: Vector | None = None
    ramp_time_s: float = Field(0.0, ge=0)
    goal: Vector | None = None
    waypoints: tuple[Vector, ...] | None = None
    move_time_s: float = Field(5.0, gt=0)
    start_time_s: float = Field(0.0, ge=0)
    initial_noise: Vector | None = None
    max_position_error_m: float = Field(2.0, gt=0, le=100)

    @model_validator(mode="after")
    def _fields_for_kind(self) -> TaskConfig:
        if self.kind == "trigonometric" and (self.amplitude is None or self.frequency_hz is None):
            raise ValueError("task.amplitude and task.frequency_hz are needed for trigonometric")
        if self.kind == "quintic" and self.goal is None:
            raise ValueError("task.goal is needed for quintic")
        if self.kind == "waypoints" and not self.waypoints:
            raise ValueError("task.waypoints is needed for waypoints")
        if self.ramp_time_s > 0 and self.kind != "trigonometric":
            raise ValueError(f"task.ramp_time_s={self.ramp_time_s} is for kind "
                             f"'trigonometric' (this task is {self.kind!r})")
        return self


class MeasurementConfig(StrictModel):
    """What the controller and the policy measure (motion capture and onboard filter).

    Attributes:
        rate_hz: Mocap sampling rate (Hz); ``None`` samples every physics step.
        latency_s: Mocap latency (s).
        position_noise_m: Half-width of uniform noise on measured positions (m).
        angle_noise_deg: Half-width of uniform noise on measured attitudes (deg), a
            rotation about a random axis.
        velocity_noise_m_s: Half-width of uniform noise on measured velocities (m/s).
    """

    rate_hz: float | None = Field(None, gt=0)
    latency_s: float = Field(0.0, ge=0, le=0.5)
    position_noise_m: float = Field(0.0, ge=0)
    angle_noise_deg: float = Field(0.0, ge=0)
    velocity_noise_m_s: float = Field(0.0, ge=0)


class ModelErrorConfig(StrictModel):
    """How the controller's nominal model differs from the simulated truth.

    Attributes:
        cable_length_scale: Nominal cable length / true length.
        payload_mass_scale: Nominal load mass / true mass.
        quad_mass_scale: Nominal quadrotor mass / true mass.
    """

    cable_length_scale: float = Field(1.0, gt=0)
    payload_mass_scale: float = Field(1.0, gt=0)
    quad_mass_scale: float = Field(1.0, gt=0)


class RandomDisturbanceConfig(StrictModel):
    """Disturbances drawn per episode from the env's generator (at ``reset``).

    Each force component is uniform in [-max, max] (so both direction and magnitude vary),
    and the onset time uniform in ``start_time_s``. The drawn values replace the fixed ones
    of :class:`DisturbanceConfig`.

    Attributes:
        low_level_force_max_n: Per-axis bound of the low-level bias force (N).
        quad_force_max_n: Per-axis bound of the external force on every quadrotor (N).
        load_force_max_n: Per-axis bound of the external force on the load (N).
        start_time_s: (earliest, latest) onset time (s).
    """

    low_level_force_max_n: float = Field(0.0, ge=0, le=100)
    quad_force_max_n: float = Field(0.0, ge=0, le=100)
    load_force_max_n: float = Field(0.0, ge=0, le=100)
    start_time_s: tuple[float, float] = (0.0, 0.0)

    @model_validator(mode="after")
    def _ordered(self) -> RandomDisturbanceConfig:
        lo, hi = self.start_time_s
        if not 0 <= lo <= hi:
            raise ValueError(f"disturbance.random.start_time_s={self.start_time_s} must be "
                             "0 <= earliest <= latest")
        return self


class DisturbanceConfig(StrictModel):
    """External disturbances (world frame, N), active from ``start_time_s``.

    Attributes:
        low_level_force_n: Force added by every vehicle's low-level loop (Fly-Crane
            paper, eq. (32)): a bias of the commanded force.
        quad_force_n: External force on every quadrotor (wind), N.
        load_force_n: External force on the load, N.
        load_torque_n_m: External torque on a rigid load (the FPR's platform), N m.
        start_time_s: Time the disturbances start (s).
        random: Draw the forces and the onset per episode instead (``None``: fixed).
    """

    low_level_force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quad_force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    load_force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    load_torque_n_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    start_time_s: float = Field(0.0, ge=0)
    random: RandomDisturbanceConfig | None = None

    @property
    def active(self) -> bool:
        """True if this scenario applies any disturbance."""
        return self.random is not None or any(
            any(v) for v in (self.low_level_force_n, self.quad_force_n, self.load_force_n,
                             self.load_torque_n_m))


class RandomizationConfig(StrictModel):
    """Physical parameters drawn per episode (uniform in [low, high]).

    Drawn from the env's own generator, as scales of the configured values; the
    controllers' nominal model keeps the configured ones (so this is model error that
    changes every episode).

    Attributes:
        payload_mass_scale: Load mass and inertia.
        quad_mass_scale: Each quadrotor's mass and inertia (drawn per quadrotor).
        thrust_scale: Every rotor's thrust per command (a thrust-coefficient error).
        cable_length_scale: Every cable's length (one draw for the team); the episode
            starts with the drawn lengths taut.
        motor_time_constant_scale: The rotors' lag time constant (needs
            ``quadrotor.motor_time_constant > 0``).
        noise_scale: The scenario's measurement-noise amplitudes.
    """

    payload_mass_scale: tuple[float, float] = (1.0, 1.0)
    quad_mass_scale: tuple[float, float] = (1.0, 1.0)
    thrust_scale: tuple[float, float] = (1.0, 1.0)
    cable_length_scale: tuple[float, float] = (1.0, 1.0)
    motor_time_constant_scale: tuple[float, float] = (1.0, 1.0)
    noise_scale: tuple[float, float] = (1.0, 1.0)

    @model_validator(mode="after")
    def _ranges(self) -> RandomizationConfig:
        for name in ("payload_mass_scale", "quad_mass_scale", "thrust_scale",
                     "cable_length_scale", "motor_time_constant_scale", "noise_scale"):
            lo, hi = getattr(self, name)
            if not 0.2 <= lo <= hi <= 5.0:
                raise ValueError(f"randomization.{name}={(lo, hi)} must satisfy "
                                 "0.2 <= low <= high <= 5")
        return self

    @property
    def active(self) -> bool:
        """True if any range is not the single value 1."""
        return any(r != (1.0, 1.0) for r in (
            self.payload_mass_scale, self.quad_mass_scale, self.thrust_scale,
            self.cable_length_scale, self.motor_time_constant_scale, self.noise_scale))


class FaultConfig(StrictModel):
    """A fault of one quadrotor (or of the links) in a time window.

    See :mod:`multilift.envs.models.faults`.

    Attributes:
        kind: ``motor`` (its rotors give ``thrust_scale`` times the commanded thrust),
            ``comm`` (its links, or all links with ``quadrotor: null``, are lost) or
            ``sensor`` (its own position measurement is biased by ``position_bias_m``).
        quadrotor: Index of the quadrotor hit (``null`` for all links of ``comm``).
        start_time_s: When the fault starts (s).
        end_time_s: When it ends (s); ``None`` for the rest of the episode.
        thrust_scale: ``motor``: 0.7 a weakened motor set, 0 a failed quadrotor.
        position_bias_m: ``sensor``: bias of the measured position (m, world frame).
    """

    kind: Literal["motor", "comm", "sensor"]
    quadrotor: int | None = Field(0, ge=0, le=63)
    start_time_s: float = Field(0.0, ge=0)
    end_time_s: float | None = Field(None, gt=0)
    thrust_scale: float = Field(0.7, ge=0, le=1)
    position_bias_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @model_validator(mode="after")
    def _window(self) -> FaultConfig:
        if self.end_time_s is not None and self.end_time_s <= self.start_time_s:
            raise ValueError(f"faults: end_time_s={self.end_time_s} must follow "
                             f"start_time_s={self.start_time_s}")
        return self


class ScenarioConfig(StrictModel):
    """One scenario of one system.

    Attributes:
        name: ``system/name``.
        description: One line for ``multilift list`` and the results table.
        control_rate_hz: Outer-loop rate (Hz); must divide the physics rate.
        payload_mass: True load mass (kg); ``None`` keeps the system config's.
        task: The reference.
        measurement: Sensing.
        model_error: Nominal-model error.
        disturbance: Disturbances.
        randomization: Physical parameters drawn per episode (domain randomisation).
        faults: Agent faults (motor, communication, sensor) in time windows.
        controller_gains: Per-controller gain overrides for this scenario.
        system_config: Overrides merged over the system config for this scenario (the
            FPR's contact plate: ``{"surface": {"enabled": true}}``).
    """

    name: str
    description: str = ""
    control_rate_hz: float = Field(100.0, gt=0)
    payload_mass: float | None = Field(None, gt=0)
    task: TaskConfig = TaskConfig()
    measurement: MeasurementConfig = MeasurementConfig()
    model_error: ModelErrorConfig = ModelErrorConfig()
    disturbance: DisturbanceConfig = DisturbanceConfig()
    randomization: RandomizationConfig = RandomizationConfig()
    faults: tuple[FaultConfig, ...] = ()
    controller_gains: dict[str, dict[str, Any]] = Field(default_factory=dict)
    system_config: dict[str, Any] = Field(default_factory=dict)

    @property
    def system(self) -> str:
        """The system part of the name."""
        return self.name.split("/", 1)[0]


@cache
def _scenario_table(system: str) -> dict[str, dict[str, Any]]:
    ref = resources.files("multilift.configs").joinpath(f"scenarios/{system}.yaml")
    if not ref.is_file():
        return {}
    data = yaml.safe_load(ref.read_text(encoding="utf-8")) or {}
    return data


def scenario_names(system: str) -> list[str]:
    """Names (``system/name``) of the scenarios shipped for ``system``."""
    return [f"{system}/{k}" for k in _scenario_table(system)]


def load_scenario(
    scenario: str | Mapping[str, Any] | ScenarioConfig | None, system: str
) -> ScenarioConfig:
    """Resolve a scenario name, dict or config for ``system``.

    A dict may carry ``base: name`` to start from a shipped scenario.

    Raises:
        ValueError: for unknown names or invalid fields, naming them.
    """
    if isinstance(scenario, ScenarioConfig):
        return scenario
    table = _scenario_table(system)
    if scenario is None:
        scenario = f"{system}/hover"
    if isinstance(scenario, str):
        sys_name, _, short = scenario.partition("/")
        if sys_name != system or short not in table:
            raise ValueError(
                f"scenario={scenario!r} is unknown; known for {system}: {scenario_names(system)}"
            )
        data = {"name": scenario, **table[short]}
    elif isinstance(scenario, Mapping):
        data = dict(scenario)
        base = data.pop("base", None)
        if base is not None:
            base_short = str(base).partition("/")[2] or str(base)
            if base_short not in table:
                raise ValueError(f"scenario.base={base!r} is unknown for {system}")
            data = deep_merge(table[base_short], data)
        data.setdefault("name", f"{system}/custom")
    else:
        raise TypeError(f"scenario must be a name, a dict or a ScenarioConfig, got {scenario!r}")
    try:
        return ScenarioConfig.model_validate(data)
    except ValidationError as err:
        raise validation_error_to_value_error(err, "scenario") from None
