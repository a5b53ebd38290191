"""Shared Gymnasium env over a :class:`~multilift.envs.sim.simulation.CableSimulation`.

A system env (ACTS, Fly-Crane) subclasses :class:`CableTeamEnv` and supplies its
coordinates through a few hooks: the home configuration, the positions a configuration
puts the bodies at, and the coordinates of a measured state (through the nominal model).
Everything else — scenario, action mapping, noise, reward terms, termination, ``info``,
rendering — lives here once.
"""

from __future__ import annotations

import os
from abc import abstractmethod
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from multilift.envs.action_map import ActionMap
from multilift.envs.config import SystemConfig, load_system_config, with_cable_length
from multilift.envs.measurement import add_noise
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.reference import Reference
from multilift.envs.scenario import ScenarioConfig, load_scenario
from multilift.envs.sim.simulation import CableSimulation, quats_to_rots, thrust_axes
from multilift.envs.trajectories import make_trajectory

FloatArray = NDArray[np.float64]
FIDELITIES = ("rigid_body", "ideal_thrust")

#: Reward weights: r = alive - w_pos |e_p| - w_angle |e_angles| - w_effort |a|^2 / n.
DEFAULT_REWARD_WEIGHTS = {"alive": 1.0, "position": 2.0, "angle": 0.5, "effort": 0.02}
#: Distance (m) from the reference beyond which the episode ends as diverged.
MAX_TRACKING_ERROR_M = 2.0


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


def wrap_angles(err: FloatArray, mask: FloatArray) -> FloatArray:
    """Wrap the angle entries (last axis) of error vectors into (-pi, pi]."""
    out = np.array(err, dtype=float)
    out[..., mask] = np.pi - np.mod(np.pi - out[..., mask], 2.0 * np.pi)
    return out


def observation_vector(
    q_err: FloatArray, qd_err: FloatArray, ref_acc: FloatArray, meas: Mapping[str, FloatArray],
    rigid: bool,
) -> np.ndarray:
    """The observation (float32) from measured errors and state; batch dims allowed.

    Layout: e_q, e_qdot, qddot_d, quadrotor positions relative to the load, quadrotor
    velocities, load velocity, and for rigid bodies the quadrotors' thrust axes.
    """
    lead = q_err.shape[:-1]
    rel = meas["quad_pos"] - meas["load_pos"][..., None, :]
    parts = [q_err, qd_err, ref_acc, rel.reshape(lead + (-1,)),
             meas["quad_vel"].reshape(lead + (-1,)), meas["load_vel"]]
    if rigid:
        parts.append(thrust_axes(meas["quad_quat"]).reshape(lead + (-1,)))
    return np.concatenate(parts, axis=-1).astype(np.float32)


def reward_terms(
    weights: Mapping[str, float], position_error: Any, angle_error: Any, action: FloatArray,
    crashed: Any, n_quadrotors: int,
) -> dict[str, Any]:
    """Named reward terms (they sum to the reward); scalars or (N,) arrays."""
    return {
        "reward_alive": np.where(crashed, 0.0, weights["alive"]),
        "reward_position": -weights["position"] * position_error,
        "reward_angle": -weights["angle"] * angle_error,
        "reward_effort": -weights["effort"] * np.sum(np.square(action), axis=-1) / n_quadrotors,
    }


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
    #: Whether :meth:`coordinates` accepts leading batch dimensions (batched fast path).
    coordinates_broadcast: bool = False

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
        compute_capacity_margin: bool = False,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 640),
    ) -> None:
        super().__init__()
        if fidelity not in FIDELITIES:
            raise ValueError(f"fidelity={fidelity!r} must be one of {FIDELITIES}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode={render_mode!r} must be one of {self.metadata['render_modes']}"
            )
        self.scenario = load_scenario(scenario, self.system)
        cfg = load_system_config(self.system, config)
        mass = payload_mass if payload_mass is not None else self.scenario.payload_mass
        if mass is not None:
            if not np.isfinite(mass) or mass <= 0:
                raise ValueError(f"payload_mass={mass} must be a positive number of kg")
            cfg = load_system_config(self.system, cfg, load={"mass": float(mass)})
        if cable_length is not None:
            if not np.isfinite(cable_length) or cable_length <= 0:
                raise ValueError(f"cable_length={cable_length} must be a positive length in m")
            cfg = with_cable_length(cfg, float(cable_length))
        self.config = cfg
        self.truth = CableSystemModel.from_config(cfg)
        rate = control_rate_hz if control_rate_hz is not None else self.scenario.control_rate_hz
        self.action_level = action_level or self.default_action_level
        self.fidelity = fidelity
        self.reward_weights = dict(DEFAULT_REWARD_WEIGHTS)
        for key, value in (reward_weights or {}).items():
            if key not in DEFAULT_REWARD_WEIGHTS:
                raise ValueError(
                    f"reward_weights key {key!r} unknown; allowed {list(DEFAULT_REWARD_WEIGHTS)}"
                )
            self.reward_weights[key] = float(value)
        self.compute_capacity_margin = compute_capacity_margin
        self.home = self._home_coordinates(cfg)
        self.trajectory = make_trajectory(self.scenario.task, self.home, self.angle_mask)
        quad_pos, load_pos, load_quat = self._positions_from_coordinates(self.home, cfg)
        meas = self.scenario.measurement
        self.sim = CableSimulation(
            cfg, quad_pos, load_pos, load_quat, fidelity=fidelity,
            action_level=self.action_level, control_rate_hz=rate,
            meas_rate_hz=meas.rate_hz, meas_latency_s=meas.latency_s,
        )
        self.action_map = ActionMap(self.action_level, cfg.quadrotor, cfg.n_quadrotors)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.action_map.size,), np.float32)
        k, n = self.angle_mask.size, cfg.n_quadrotors
        self._obs_size = 3 * k + 6 * n + 3 + (3 * n if fidelity == "rigid_body" else 0)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (self._obs_size,), np.float32)
        self.render_mode = render_mode
        self._render_size = render_size
        self._renderer: Any = None
        self._viewer: Any = None
        self._measurement: dict[str, FloatArray] = {}
        self._reference = self.trajectory(0.0)

    # ------------------------------------------------------------------ hooks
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
        """Controller coordinates and their rates of a measured state."""

    # ------------------------------------------------------------------ Gymnasium API
    @property
    def model(self) -> Any:
        """The MuJoCo ``MjModel``."""
        return self.sim.model

    @property
    def data(self) -> Any:
        """The MuJoCo ``MjData``."""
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
        """True state (DESIGN.md contract); see :meth:`CableSimulation.physical_state`."""
        return self.sim.physical_state()

    def measurement(self) -> dict[str, FloatArray]:
        """What a controller measures now (mocap rate, latency and noise applied)."""
        return self._measurement

    def reference(self) -> Reference:
        """The reference at the present time."""
        return self._reference

    def true_coordinates(self) -> FloatArray:
        """Controller coordinates of the true state now (computed once per step)."""
        return self._q_true.copy()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode near the reference's start, at rest, in trim attitude."""
        super().reset(seed=seed)
        ref0 = self.trajectory(0.0)
        noise = self._initial_noise()
        q0 = ref0.pos + self.np_random.uniform(-noise, noise)
        quad_pos, load_pos, load_quat = self._positions_from_coordinates(q0, self.config)
        thrust = self._static_thrusts(quad_pos, load_pos, load_quat)
        quats = (np.stack([trim_quaternion(f) for f in thrust])
                 if self.fidelity == "rigid_body" else None)
        self.sim.reset(quad_pos, load_pos, load_quat, quad_quats=quats,
                       rotor_thrusts=np.linalg.norm(thrust, axis=1) / 4.0)
        self._reference = ref0
        self._disturbance_on = False
        self._sense()
        obs = self._observation()
        return obs, self._info(np.zeros(self.action_map.size), crashed=False)

    @property
    def ideal_sensing(self) -> bool:
        """True when the scenario measures the true state (no rate, latency or noise)."""
        m = self.scenario.measurement
        return (m.rate_hz is None and m.latency_s == 0 and m.position_noise_m == 0
                and m.angle_noise_deg == 0 and m.velocity_noise_m_s == 0)

    def _sense(self) -> None:
        """Read the true state and the measurement once per step, with their coordinates."""
        self._state = self.sim.physical_state()
        if self.ideal_sensing:
            self._measurement = {
                k: v for k, v in self._state.items() if k not in ("cable_tension", "thrust")
            }
            self._q_meas, self._qd_meas = self.coordinates(self._measurement)
            self._q_true = self._q_meas
        else:
            self._measurement = add_noise(
                self.sim.measured_state(), self.scenario.measurement, self.np_random
            )
            self._q_meas, self._qd_meas = self.coordinates(self._measurement)
            self._q_true = self.coordinates(self._state)[0]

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
        a = np.asarray(action, dtype=float)
        if a.shape != (self.action_map.size,):
            raise ValueError(
                f"action shape {a.shape} must be ({self.action_map.size},) for "
                f"{self.truth.n} quadrotors at action_level={self.action_level!r}"
            )
        if not np.all(np.isfinite(a)):
            raise ValueError("action contains NaN or inf; allowed range is [-1, 1]")
        clipped = np.clip(a, -1.0, 1.0)
        self._apply_disturbances()
        self.sim.step(self.action_map.to_physical(clipped))
        self._reference = self.trajectory(float(self.sim.data.time))
        self._sense()
        events = self.sim.contact_events()
        crashed = events.any or self.sim.diverged() or self._too_far()
        obs = self._observation()
        info = self._info(clipped, crashed=crashed)
        info["action_clipped"] = bool(np.any(clipped != a))
        info["saturated"] = info["action_clipped"] or info["saturated"]
        info["contacts"] = events
        reward = float(sum(v for k, v in info.items() if k.startswith("reward_")))
        truncated = (not crashed) and self.sim.data.time >= self.scenario.task.duration_s - 1e-9
        if self.render_mode == "human":
            self.render()
        return obs, reward, bool(crashed), bool(truncated), info

    def _apply_disturbances(self) -> None:
        dist = self.scenario.disturbance
        if self._disturbance_on or self.sim.data.time < dist.start_time_s - 1e-12:
            return
        n = self.truth.n
        self.sim.bias_force[:] = np.asarray(dist.low_level_force_n)
        self.sim.set_external_forces(
            np.tile(dist.quad_force_n, (n, 1)), np.asarray(dist.load_force_n)
        )
        self._disturbance_on = True

    def _too_far(self) -> bool:
        load = self._state["load_pos"]
        return bool(np.linalg.norm(load - self._reference.pos[:3]) > MAX_TRACKING_ERROR_M)

    # ------------------------------------------------------------------ obs, reward, info
    def _observation(self) -> np.ndarray:
        ref = self._reference
        return observation_vector(
            wrap_angles(ref.pos - self._q_meas, self.angle_mask), ref.vel - self._qd_meas,
            ref.acc, self._measurement, self.fidelity == "rigid_body",
        )

    def tracking_errors(self) -> dict[str, float]:
        """True tracking errors now: load position (m) and coordinate angles (rad)."""
        err = wrap_angles(self._reference.pos - self._q_true, self.angle_mask)
        return {
            "position_error_m": float(np.sqrt(err[0] ** 2 + err[1] ** 2 + err[2] ** 2)),
            "angle_error_rad": float(np.linalg.norm(err[self.angle_mask])),
        }

    def _info(self, action: FloatArray, crashed: bool) -> dict[str, Any]:
        state = self._state
        errors = self.tracking_errors()
        w = self.reward_weights
        info: dict[str, Any] = {
            "time": float(state["time"]),
            "cable_tension": state["cable_tension"],
            "thrust": state["thrust"],
            "saturated": bool(self.sim.saturated.any()),
            "saturated_per_quad": self.sim.saturated.copy(),
            **errors,
        }
        terms = reward_terms(w, errors["position_error_m"], errors["angle_error_rad"], action,
                             crashed, self.truth.n)
        info.update({k: float(v) for k, v in terms.items()})
        if self.compute_capacity_margin:
            info["capacity_margin"] = self.capacity_margin(state)
        return info

    def capacity_margin(self, state: Mapping[str, FloatArray] | None = None) -> float:
        """Capacity margin gamma (N) of the true configuration, at the reference acceleration."""
        from multilift.envs.models.wrench import system_capacity_margin

        state = self._state if state is None else state
        rot = quats_to_rots(state["load_quat"]) if self.truth.d == 6 else None
        return float(
            system_capacity_margin(
                self.truth, state["quad_pos"], state["load_pos"], load_rot=rot,
                load_acc=self._reference.acc[:3],
            )
        )

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        """Render a frame (``rgb_array``) or update the viewer (``human``)."""
        if self.render_mode == "rgb_array":
            if self._renderer is None:
                import mujoco

                height, width = self._render_size
                self._renderer = mujoco.Renderer(self.sim.model, height, width)
            self._renderer.update_scene(self.sim.data, camera="track")
            return self._renderer.render()
        if self.render_mode == "human":
            if self._viewer is None:
                if not os.environ.get("DISPLAY"):
                    raise RuntimeError("render_mode='human' needs a display; use 'rgb_array'")
                import mujoco.viewer

                self._viewer = mujoco.viewer.launch_passive(self.sim.model, self.sim.data)
            self._viewer.sync()
        return None

    def close(self) -> None:
        """Release the renderer and viewer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
