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
from multilift.configs.strict_model import StrictModel

Vector = tuple[float, ...]


class HarshStartConfig(StrictModel):
    """A harsh start, drawn per episode from the env's generator (recovery scenarios).

    Applied at ``reset`` to the configuration of the reference's start (after
    ``task.initial_noise``), in this order (:mod:`multilift.envs.core.harsh_start`):

    1. the whole team is shifted by an offset of uniform direction and length uniform in
       [0, ``load_offset_max_m``]: the load starts that far from its target;
    2. a number of quadrotors uniform in ``slack_quadrotors`` (chosen uniformly) move
       toward the centroid of their cables' anchors, their distance to it shrunk by a
       fraction uniform in ``slack_shortening``: their cables start slack (shorter than
       their length), the others taut, at their length;
    3. each quadrotor is tilted from its trim attitude by an angle uniform in
       [0, ``tilt_max_deg``] about an axis of uniform direction (``rigid_body`` only: the
       other fidelities have no attitude to tilt); a slack quadrotor's trim is hover;
    4. the load gets a velocity of uniform direction and speed uniform in
       [0, ``speed_max_m_s``]; each quadrotor the load's plus one of uniform direction
       and speed in [0, ``speed_max_m_s``], less its components along its taut cables (a
       taut cable neither stretches nor shortens at the start), shortened where the sum
       would exceed ``speed_max_m_s``. A rigid load does not rotate.

    A draw that puts a quadrotor within the ground clearance, two quadrotors (or a
    quadrotor and the load) in contact, or the load within the ground clearance is drawn
    again (up to :data:`~multilift.envs.core.harsh_start.MAX_DRAWS` times).

    Attributes:
        load_offset_max_m: Largest load distance from its target at the start (m).
        speed_max_m_s: Largest speed of the load and of each quadrotor (m/s).
        tilt_max_deg: Largest tilt of a quadrotor from its trim attitude (deg).
        slack_quadrotors: (fewest, most) quadrotors whose cables start slack.
        slack_shortening: (low, high) fraction of a slack quadrotor's distance to its
            anchors' centroid taken off (0 < low <= high < 1).
    """

    load_offset_max_m: float = Field(0.5, ge=0, le=2)
    speed_max_m_s: float = Field(1.5, ge=0, le=5)
    tilt_max_deg: float = Field(30.0, ge=0, le=60)
    slack_quadrotors: tuple[int, int] = (0, 0)
    slack_shortening: tuple[float, float] = (0.05, 0.3)

    @model_validator(mode="after")
    def _ranges(self) -> HarshStartConfig:
        lo, hi = self.slack_quadrotors
        if not 0 <= lo <= hi <= 63:
            raise ValueError(f"task.harsh_start.slack_quadrotors={self.slack_quadrotors} "
                             "must satisfy 0 <= fewest <= most (at most the team size)")
        lo_s, hi_s = self.slack_shortening
        if not 0 < lo_s <= hi_s < 1:
            raise ValueError(f"task.harsh_start.slack_shortening={self.slack_shortening} "
                             "must satisfy 0 < low <= high < 1")
        return self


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
        harsh_start: A harsh start drawn per episode on top of ``initial_noise`` (the
            recovery scenarios); ``None`` for none.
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
    harsh_start: HarshStartConfig | None = None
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


class RandomFaultConfig(StrictModel):
    """What of a fault is drawn per episode, from the env's generator (at ``reset``).

    Attributes:
        start_time_s: (earliest, latest) start time (s), drawn uniformly; ``None`` keeps
            the fault's own ``start_time_s``.
        quadrotor: Draw the quadrotor hit uniformly among the team (replaces the fault's
            ``quadrotor``).
    """

    start_time_s: tuple[float, float] | None = None
    quadrotor: bool = False

    @model_validator(mode="after")
    def _ordered(self) -> RandomFaultConfig:
        if self.start_time_s is not None:
            lo, hi = self.start_time_s
            if not 0 <= lo <= hi:
                raise ValueError(f"faults.random.start_time_s={self.start_time_s} must be "
                                 "0 <= earliest <= latest")
        return self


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
        random: ``motor``: start time and quadrotor drawn per episode instead
            (``None``: fixed).
    """

    kind: Literal["motor", "comm", "sensor"]
    quadrotor: int | None = Field(0, ge=0, le=63)
    start_time_s: float = Field(0.0, ge=0)
    end_time_s: float | None = Field(None, gt=0)
    thrust_scale: float = Field(0.7, ge=0, le=1)
    position_bias_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    random: RandomFaultConfig | None = None

    @model_validator(mode="after")
    def _window(self) -> FaultConfig:
        if self.random is not None and self.kind != "motor":
            raise ValueError(f"faults.random: only motor faults are drawn per episode, not "
                             f"{self.kind!r} (the decentralized baselines read those from "
                             "the scenario)")
        if self.end_time_s is not None and self.end_time_s <= self.latest_start_s:
            raise ValueError(f"faults: end_time_s={self.end_time_s} must follow "
                             f"start_time_s={self.latest_start_s}")
        return self

    @property
    def latest_start_s(self) -> float:
        """The latest time this fault can start (s): its start, or its drawn window's end."""
        if self.random is not None and self.random.start_time_s is not None:
            return self.random.start_time_s[1]
        return self.start_time_s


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

    @model_validator(mode="after")
    def _faults_in_episode(self) -> ScenarioConfig:
        for k, fault in enumerate(self.faults):
            if fault.latest_start_s >= self.task.duration_s:
                where = ("random.start_time_s" if fault.random is not None
                         and fault.random.start_time_s is not None else "start_time_s")
                raise ValueError(f"faults[{k}].{where}: the fault may start at "
                                 f"{fault.latest_start_s} s, not before the episode's end "
                                 f"(task.duration_s={self.task.duration_s}); allowed: "
                                 f"[0, {self.task.duration_s})")
        return self

    @property
    def system(self) -> str:
        """The system of the name (``cableteam`` for ``cableteam4/fault-quad-lost``)."""
        return scenario_system(self.name)


def scenario_system(name: str) -> str:
    """The system a scenario name belongs to: its prefix, less a team-size suffix.

    ``acts/hover`` is the ACTS's; ``cableteam4/fault-quad-lost`` is a scenario of
    ``cableteam`` flown by a team of four (a team-size family, see :func:`load_scenario`).
    """
    return name.partition("/")[0].rstrip("0123456789")


@cache
def _scenario_table(system: str) -> dict[str, dict[str, Any]]:
    ref = resources.files("multilift.configs").joinpath(f"scenarios/{system}.yaml")
    if not ref.is_file():
        return {}
    data = yaml.safe_load(ref.read_text(encoding="utf-8")) or {}
    return data


def scenario_names(system: str) -> list[str]:
    """Names (``system/name``) of the scenarios shipped for ``system``.

    A key that is a whole name (``cableteam4/fault-quad-lost``) is a team-size family's.
    """
    return [k if "/" in k else f"{system}/{k}" for k in _scenario_table(system)]


def _team_size_entry(name: str, system: str, entry: Mapping[str, Any]) -> dict[str, Any]:
    """A team-size family's entry (``cableteam4/...``), checked against its team size.

    Raises:
        ValueError: when the name's size and the entry's ``system_config.n_quadrotors``
            differ.
    """
    size = name.partition("/")[0][len(system):]
    n = dict(entry.get("system_config") or {}).get("n_quadrotors")
    if size and str(n) != size:
        raise ValueError(f"scenario {name!r}: its system_config.n_quadrotors={n!r} must be "
                         f"the name's team size {size}")
    return dict(entry)


def load_scenario(
    scenario: str | Mapping[str, Any] | ScenarioConfig | None, system: str
) -> ScenarioConfig:
    """Resolve a scenario name, dict or config for ``system``.

    A dict may carry ``base: name`` to start from a shipped scenario. A shipped key that
    is a whole name, ``<system><n>/<name>`` (``cableteam4/fault-quad-lost``), is a
    team-size family's scenario: its ``system_config`` sets ``n_quadrotors: <n>``.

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
        if scenario in table and scenario_system(scenario) == system:
            data = {"name": scenario, **_team_size_entry(scenario, system, table[scenario])}
        elif sys_name == system and short in table:
            data = {"name": scenario, **table[short]}
        else:
            raise ValueError(
                f"scenario={scenario!r} is unknown; known for {system}: {scenario_names(system)}"
            )
    elif isinstance(scenario, Mapping):
        data = dict(scenario)
        base = data.pop("base", None)
        if base is not None:
            base_short = str(base) if str(base) in table else (
                str(base).partition("/")[2] or str(base))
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
