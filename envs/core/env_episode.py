"""The episode start of :class:`~multilift.envs.core.base_env.TeamEnv`: reset and draws.

``reset`` places the team near the reference's start, at rest, in trim attitude (or in
the scenario's harsh start, ``task.harsh_start``), and draws everything random of the
episode from the env's seeded generator: the initial coordinates, the physical parameters
(``scenario.randomization``), the harsh start, the disturbance and, each step, the
measurement noise. The disturbance switches on at its start time.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from multilift.configs.schema import SystemConfig
from multilift.envs.core.env_host import TeamEnvHost
from multilift.envs.core.harsh_start import HarshStart, draw_harsh_start
from multilift.envs.core.randomization import draw_disturbance, draw_physical
from multilift.envs.models.rotations import quaternion_from_rotation, rotation_from_quaternion
from multilift.envs.sim.simulation import CableSimulation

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


class EpisodeMixin(TeamEnvHost):
    """Reset and the episode's draws, for :class:`~multilift.envs.core.base_env.TeamEnv`.

    A mixin: it uses the env's simulation, step kernel, scenario and generator.
    """

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode near the reference's start, at rest, in trim attitude.

        With ``task.harsh_start`` the team starts off target instead: shifted, moving,
        tilted, some cables slack (:mod:`multilift.envs.core.harsh_start`).
        """
        super().reset(seed=seed)  # type: ignore[misc]  # gym.Env's, next in the env's MRO
        ref0 = self.trajectory(0.0)
        noise = self._initial_noise()
        q0 = ref0.pos + self.np_random.uniform(-noise, noise)
        geometry = self._draw_physical_scales()
        quad_pos, load_pos, load_quat = self._positions_from_coordinates(q0, geometry)
        thrust = self._static_thrusts(quad_pos, load_pos, load_quat)
        start = self._draw_harsh_start(geometry, quad_pos, load_pos, load_quat, thrust)
        if start is not None:
            quad_pos, load_pos, thrust = start.quad_pos, start.load_pos, start.thrust
        quats = (np.stack([trim_quaternion(f) for f in thrust])
                 if self.fidelity == "rigid_body" else None)
        if start is not None and quats is not None:
            quats = np.stack([quaternion_from_rotation(tilt @ rotation_from_quaternion(q))
                              for tilt, q in zip(start.tilt, quats, strict=True)])
        weight = self.config.quadrotor.mass * self.config.physics.gravity
        self.sim.reset(quad_pos, load_pos, load_quat, quad_quats=quats,
                       quad_velocities=None if start is None else start.quad_vel,
                       load_velocity=None if start is None else start.load_vel,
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

    def _draw_harsh_start(self, geometry: SystemConfig, quad_pos: FloatArray,
                          load_pos: FloatArray, load_quat: FloatArray,
                          thrust: FloatArray) -> HarshStart | None:
        """The episode's harsh start (``task.harsh_start``), ``None`` where there is none."""
        harsh = self.scenario.task.harsh_start
        if harsh is None:
            return None
        return draw_harsh_start(harsh, geometry, quad_pos, load_pos,
                                rotation_from_quaternion(load_quat), thrust, self.np_random)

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
        # Refused at fidelity='analytic' (TeamEnv._check_analytic): MuJoCo's.
        assert isinstance(self.sim, CableSimulation)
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
