"""The step of :class:`~multilift.envs.core.base_env.TeamEnv`: the kernel call and ``info``.

``step`` checks the action, applies the disturbances and faults due, runs the compiled
step kernel for the env's copy (:meth:`_sense`) and assembles the Gymnasium return from
the kernel's scalars: the reward terms, termination and truncation, and the ``info``
dict with the physical quantities (tensions, thrusts, saturation, contact flags, errors,
the capacity margin): numbers and fixed-shape arrays only, and the termination's name.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from multilift.envs.core import kernel_layout as kl
from multilift.envs.core.env_host import TeamEnvHost
from multilift.envs.core.termination import termination_code
from multilift.envs.flight import state_row
from multilift.envs.models.reference import Reference
from multilift.envs.models.rotations import quats_to_rots
from multilift.envs.sim.simulation import CableSimulation, ContactEvents

FloatArray = NDArray[np.float64]


class StepMixin(TeamEnvHost):
    """Step, sensing and ``info``, for :class:`~multilift.envs.core.base_env.TeamEnv`.

    A mixin: it uses the env's step kernel (``_kernel``, row ``_k``), simulation and
    true model.
    """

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
        if self._sense(ref) == kl.STATUS_BAD_ACTION:
            raise ValueError("action contains NaN or inf; allowed range is [-1, 1]")
        scalars = kern.scalars[e].tolist()
        info = self._info(scalars)
        if info["termination"] is not None:
            self._ended, self._termination = True, info["termination"]
        if self.render_mode == "human":
            self.render()
        return (kern.obs[e].copy(), scalars[kl.S_REWARD], scalars[kl.S_CRASHED] > 0,
                scalars[kl.S_TRUNCATED] > 0, info)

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
        if status == kl.STATUS_SINGULAR:
            raise ValueError(
                "the measured state has no coordinates (a vertical ACTS cable or a Fly-Crane "
                "quadrotor on the line of its anchors): the kinematic Jacobian is singular"
            )
        return status

    def contact_events(self) -> ContactEvents:
        """The crash contacts found at the end of the last control period (or the reset).

        The same flags as ``info["contact_quad_quad"]``, ``["contact_quad_ground"]`` and
        ``["contact_load_ground"]``, as one object.
        """
        scalars = self._kernel.scalars[self._k]
        return ContactEvents(quad_quad=bool(scalars[kl.S_QUAD_QUAD] > 0),
                             quad_ground=bool(scalars[kl.S_QUAD_GROUND] > 0),
                             load_ground=bool(scalars[kl.S_LOAD_GROUND] > 0))

    def tracking_errors(self) -> dict[str, float]:
        """True tracking errors now: load position (m) and coordinate angles (rad)."""
        scalars = self._kernel.scalars[self._k]
        return {"position_error_m": float(scalars[kl.S_POSITION_ERROR]),
                "angle_error_rad": float(scalars[kl.S_ANGLE_ERROR])}

    def _info(self, scalars: list[float]) -> dict[str, Any]:
        kern, e = self._kernel, self._k
        state = kern.state[e]
        clipped = scalars[kl.S_ACTION_CLIPPED] > 0
        info: dict[str, Any] = {
            "time": float(state[0]),
            "cable_tension": state[self.tension_slice].copy(),
            "thrust": state[self._thrust_slice].reshape(self.truth.n, 3).copy(),
            "saturated": clipped or scalars[kl.S_SATURATED] > 0,
            "saturated_per_quad": kern.saturated[e].copy(),
            "action_clipped": clipped,
            "contact_quad_quad": scalars[kl.S_QUAD_QUAD] > 0,
            "contact_quad_ground": scalars[kl.S_QUAD_GROUND] > 0,
            "contact_load_ground": scalars[kl.S_LOAD_GROUND] > 0,
            "position_error_m": scalars[kl.S_POSITION_ERROR],
            "angle_error_rad": scalars[kl.S_ANGLE_ERROR],
            **self.task.reward_terms(scalars),
        }
        info["termination"] = self.task.termination(scalars)
        info["termination_code"] = termination_code(info["termination"])
        if self.walls_on:  # MuJoCo only: the analytic backend refuses walls
            assert isinstance(self.sim, CableSimulation)
            info.update(self.sim.wall_report())
        if self.compute_capacity_margin:
            gamma = scalars[kl.S_CAPACITY_MARGIN]  # computed in the compiled step
            info["capacity_margin"] = self.capacity_margin() if np.isnan(gamma) else gamma
            info["reward_capacity_margin"] = scalars[kl.S_REWARD_CAPACITY_MARGIN]
        return info

    def capacity_margin(self, state: Mapping[str, FloatArray] | None = None) -> float:
        """Capacity margin gamma (N) of the true configuration, at the reference acceleration.

        Through the numpy API (the same compiled code as the step's
        ``info["capacity_margin"]``), for the present state or a given one.
        """
        from multilift.envs.models.wrench import system_capacity_margin

        if state is None:
            state = state_row.split_row(self._kernel.state[self._k], self.truth.n, self.truth.m,
                                        ("quad_pos", "load_pos", "load_quat"))
        rot = quats_to_rots(state["load_quat"]) if self.truth.d == 6 else None
        return float(
            system_capacity_margin(
                self.truth, state["quad_pos"], state["load_pos"], load_rot=rot,
                load_acc=self._kernel.ref[self._k, 2, :3],
            )
        )
