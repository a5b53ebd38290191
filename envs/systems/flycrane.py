"""``multilift/FlyCrane-v1``: three quadrotors, six cables in pairs, a rigid platform."""

from __future__ import annotations

from collections.abc import Mapping
from functools import cached_property
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from multilift.configs.schema import SystemConfig
from multilift.envs.core.base_env import TeamEnv
from multilift.envs.core.observation_layout import CoordinateBlock
from multilift.envs.core.vector_env import CableTeamVectorEnv
from multilift.envs.models.flycrane import FlyCraneModel, rotation_from_euler
from multilift.envs.models.rotations import quats_to_rots, rotation_from_quaternion, wrap_angles
from multilift.envs.sim.simulation import CableSimulation

FloatArray = NDArray[np.float64]


class FlyCraneEnv(TeamEnv):
    """Fly-Crane (Sanalitra, Savino, Tognon, Cortes, Franchi).

    ## Description
    Three quadrotors (1.03 kg) carry a rigid triangular platform (0.338 kg) on six
    1.2 m cables, two per quadrotor meeting at its centre of mass: a statically rigid
    (force-closed) system whose configuration is q = [p_L, eta_L, alpha] (load position,
    ZYX Euler angles, the three cable-pair angles). The task is to make q follow a
    reference (reach a pose, a quintic move, a fast trajectory).

    ## Action Space
    ``Box(-1, 1, (9,))``: per quadrotor a reference velocity v* (m/s, scaled by
    ``quadrotor.max_velocity``) tracked onboard by u = k_R (v* - v) at the physics rate
    (``action_level="velocity"``, the paper's inner loop, eq. (6)); ``acceleration``,
    ``thrust_vector`` and ``rotor`` are available too.

    ## Observation Space
    ``Box(low, high, (57,), float32)`` (rigid-body quadrotors; +3 with
    ``integral_time_constant_s``), scaled and bounded as ACTS-v1's: e_q = q_d - q (9,
    position x10 per m, angles rad), e_qdot (9), qddot_d (9), quadrotor positions relative
    to the load (9, over cable length plus anchor radius), quadrotor velocities (9), load
    velocity (3), thrust axes (9), optionally the low-passed load position error (3) and
    (``observe_capacity_margin=True``) gamma and the 6 cable tensions over f_bar (7).
    The named table of the env's entries: ``env.unwrapped.describe_observation()``.

    ## Rewards
    As ACTS-v1, in [0, 1] and 0 only on a crash: ``reward_alive``, ``reward_position``
    and ``reward_position_coarse`` (kernels of the load position error),
    ``reward_angle`` and ``reward_angle_coarse`` (kernels of |[e_eta, e_alpha]|, the
    platform attitude and cable-pair angles), ``reward_effort``; they sum to the
    reward. A zero action is zero reference velocity (the onboard observers start at the
    static cable pull, so the team holds still).

    ## Starting State
    At rest at the reference's start (+-2 cm, +-2 deg), cables taut, quadrotors trimmed.
    The paper's take-off and lift phase (vehicles under independent position control) is
    not simulated. ``flycrane/recovery`` starts it harsh instead (``task.harsh_start``, as
    ACTS-v1's).

    ## Episode End
    ``terminated`` on a crash (contacts between quadrotors or with the ground, the
    platform on the ground, divergence, farther than the task's ``max_position_error_m``
    from the reference); ``truncated`` at the task's ``duration_s``;
    ``info["termination"]`` says which, as ACTS-v1 (``slack`` at ``fidelity="analytic"``).

    ## Info
    As ACTS-v1, plus ``eq_norm`` (||e_q||), ``w_norm`` (||w|| of eq. (11) with the true
    J, the nominal J_hat and d = vdot_R - u measured), and ``hinf_ratio`` = ||e_q||/||w||
    (0 where both vanish, inf where only w does: hover below the ``velocity`` level);
    the quantities that conditions (12)-(14) of Theorem 1 bound, at the true q and
    q_dot: ``delta2_now`` = ||dJ^T dJ|| (dJ = J_hat - J), ``iota2_now`` =
    lambda_min(J^T J) and ``rho2_now`` = ||J_dot^T J_dot|| (1/s^2); ``v_r`` (3, 3), the
    vehicles' velocities (m/s), and at the ``velocity`` level ``v_ref`` (3, 3), the
    reference velocities v_R* held during the last step. With walls (``config.walls``,
    scenario ``flycrane/fly-through``): ``wall_contact`` (a quadrotor, cable or the
    platform touches a wall; it does not end the episode), ``wall_clearance_m`` (the
    smallest distance to a wall, m) and ``load_past_walls``
    (:mod:`~multilift.envs.sim.walls`).

    ## Arguments
    As ACTS-v1, with ``config`` merged over ``configs/flycrane.yaml`` and scenarios
    ``flycrane/<name>`` (default ``flycrane/hover``); ``compute_hinf`` reads MuJoCo's
    accelerations, so not at ``fidelity="analytic"``.

    ## Version History
    - v0: first release.
    """

    system = "flycrane"
    angle_mask = np.array([False] * 3 + [True] * 6)
    observation_coordinates = (CoordinateBlock("load_position", 3, "m"),
                               CoordinateBlock("load_attitude", 3, "rad"),
                               CoordinateBlock("pair_angle", 1, "rad", "quadrotor"))
    coordinate_names = ("x_L", "y_L", "z_L", "phi", "theta", "psi", "alpha_1", "alpha_2",
                        "alpha_3")
    default_action_level = "velocity"

    @cached_property
    def nominal_model(self) -> FlyCraneModel:
        """The kinematic model of the nominal config (what the controller believes)."""
        return FlyCraneModel.from_config(self.nominal_config())

    @cached_property
    def true_model(self) -> FlyCraneModel:
        """The kinematic model of the simulated system."""
        return FlyCraneModel.from_config(self.config)

    def _home_coordinates(self, cfg: SystemConfig) -> FloatArray:
        return FlyCraneModel.from_config(cfg).q_home

    def _positions_from_coordinates(
        self, q: FloatArray, cfg: SystemConfig
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        model = FlyCraneModel.from_config(cfg)
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, rotation_from_euler(q[3:6]).reshape(-1))
        return model.forward_kinematics(q), np.asarray(q[:3]), quat

    def coordinates(self, measurement: Mapping[str, FloatArray]) -> tuple[FloatArray, FloatArray]:
        """Q and q_dot of a measured state through the nominal model (batch dims allowed)."""
        return self.nominal_model.configuration_and_rates(
            measurement["quad_pos"], measurement["quad_vel"], measurement["load_pos"],
            measurement["load_vel"], quats_to_rots(measurement["load_quat"]),
            measurement["load_omega"],
        )

    def __init__(self, *, compute_hinf: bool = False, **kwargs: Any) -> None:
        """See the class docstring; ``compute_hinf`` adds the eq. (11) terms to ``info``."""
        if not isinstance(compute_hinf, (bool, np.bool_)):
            raise TypeError(f"compute_hinf={compute_hinf!r} must be a bool")
        if compute_hinf and kwargs.get("fidelity") == "analytic":
            raise ValueError("compute_hinf=True reads MuJoCo's accelerations (qacc): use "
                             "fidelity='rigid_body' or 'ideal_thrust'")
        self.compute_hinf = bool(compute_hinf)
        super().__init__(**kwargs)

    def kernel_model_params(self) -> FloatArray:
        """The nominal anchors B_i of each pair and the pairs' normals n_k (6, 3)."""
        return np.concatenate([self.nominal_model._base, self.nominal_model._n])

    def _info(self, scalars: list[float]) -> dict[str, Any]:
        info = super()._info(scalars)
        if self.compute_hinf:
            info.update(self._hinf_terms())
        return info

    def _hinf_terms(self) -> dict[str, Any]:
        """||e_q||, ||w|| of eq. (11), their ratio and the terms of (12)-(14), true state."""
        state = self.sim.physical_state()
        true = self.true_model
        rot = rotation_from_quaternion(state["load_quat"])
        q = true.configuration_from_poses(state["quad_pos"], state["load_pos"], rot)
        J = true.jacobian(q)
        v_r = state["quad_vel"].ravel()
        q_dot = np.linalg.solve(J, v_r)
        ref = self.reference()
        e_q = wrap_angles(ref.pos - q, self.angle_mask)
        delta_j = self.nominal_model.jacobian(q) - J
        jac_dot = true.jacobian_dot(q, q_dot)
        # d = vdot_R - u: what the low level does not deliver (eq. (7)), measured.
        assert isinstance(self.sim, CableSimulation)  # compute_hinf: not at fidelity='analytic'
        qacc = self.sim.data.qacc
        vdot = np.concatenate([qacc[va: va + 3] for va in self.sim.quad_dof_addresses])
        command = self.sim.last_command
        velocity_level = self.action_level == "velocity"
        u = self.config.quadrotor.velocity_gain * (command.ravel() - v_r) if (
            velocity_level) else vdot
        d = vdot - u
        # Eq. (11): w = qdd_d + J^-1 ((Jdot - k_R dJ) qdot_d - d).
        k_r = self.config.quadrotor.velocity_gain
        rhs = (jac_dot - k_r * delta_j) @ ref.vel - d
        w = ref.acc + np.linalg.solve(J, rhs)
        eq_norm, w_norm = float(np.linalg.norm(e_q)), float(np.linalg.norm(w))
        # ||M^T M|| = sigma_max(M)^2, lambda_min(J^T J) = sigma_min(J)^2.
        sv_j = np.linalg.svd(J, compute_uv=False)
        out: dict[str, Any] = {
            "eq_norm": eq_norm, "w_norm": w_norm,
            "hinf_ratio": _ratio(eq_norm, w_norm),
            "delta2_now": float(np.linalg.norm(delta_j, 2) ** 2),
            "iota2_now": float(sv_j[-1] ** 2),
            "rho2_now": float(np.linalg.norm(jac_dot, 2) ** 2),
            "v_r": state["quad_vel"],
        }
        if velocity_level:
            out["v_ref"] = command
        return out


def _ratio(num: float, den: float) -> float:
    """Ratio num / den; 0 if both vanish, inf if only den does (never NaN: infos compare)."""
    if den > 1e-9:
        return num / den
    return 0.0 if num <= 1e-12 else float("inf")


def make_vector_env(num_envs: int = 1, **kwargs: Any) -> CableTeamVectorEnv:
    """Vector entry point of this system's id: ``num_envs`` copies stepped as one batch."""
    return CableTeamVectorEnv(FlyCraneEnv, num_envs, **kwargs)
