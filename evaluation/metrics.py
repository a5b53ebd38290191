"""Per-run metrics, named with their units (README.md, "Evaluation").

A :class:`RunRecorder` collects what each step reports; :meth:`RunRecorder.metrics`
reduces it. Metrics that do not apply to a system are ``None`` (JSON ``null``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from multilift.envs.models.rotations import wrap_angles
from multilift.evaluation.fault_metrics import LOST_QUADROTOR_KEYS, LostQuadrotorRecorder
from multilift.evaluation.recovery import attitude_error_deg, off_target_text, recovery_metrics

#: A run succeeds if it does not crash and its RMS load position error stays below this (m).
SUCCESS_RMS_POSITION_M = 0.1
#: A cable below this tension (N) counts as slack.
SLACK_TENSION_N = 1e-3
#: Relative looseness of the planned bounds (21) in the verdicts on conditions (12)-(14)
#: (the paper's delta^2 = 0.055 is about 7% above the planned extreme, 0.0512 here).
BOUND_MARGIN = 0.10


def crash_text(reason: str | None, time: float | None) -> str:
    """``"terminated: <reason> at <time> s"``, the failure reason of a crashed run."""
    at = "" if time is None else f" at {time:.2f} s"
    return f"terminated: {reason or 'crash'}{at}"


@dataclass
class RunRecorder:
    """Time series of one episode."""

    angle_mask: np.ndarray
    rigid_load: bool
    coordinate_names: tuple[str, ...] = ()
    time: list[float] = field(default_factory=list)
    position_error: list[float] = field(default_factory=list)
    coordinate_error: list[np.ndarray] = field(default_factory=list)
    reference: list[np.ndarray] = field(default_factory=list)
    actual: list[np.ndarray] = field(default_factory=list)
    capacity_margin: list[float] = field(default_factory=list)
    tension: list[np.ndarray] = field(default_factory=list)
    thrust_norm: list[np.ndarray] = field(default_factory=list)
    saturated: list[bool] = field(default_factory=list)
    eq_norm: list[float] = field(default_factory=list)
    w_norm: list[float] = field(default_factory=list)
    #: Terms bounded by conditions (12)-(14) (Fly-Crane): ||dJ^T dJ||, lambda_min(J^T J),
    #: ||J_dot^T J_dot|| at the true state.
    delta2: list[float] = field(default_factory=list)
    iota2: list[float] = field(default_factory=list)
    rho2: list[float] = field(default_factory=list)
    #: The bounds (delta^2, iota^2, rho^2) of (21) along the planned trajectory.
    planned_bounds: tuple[float, float, float] | None = None
    #: Vehicle reference velocities v_R* and velocities v_R (n, 3), m/s, when reported.
    v_ref: list[np.ndarray] = field(default_factory=list)
    v_r: list[np.ndarray] = field(default_factory=list)
    #: The FPR: the true wrench on the platform and the controller's estimate (6,) (force N,
    #: torque N m, world), the tool's contact force and the desired push (N).
    external_wrench: list[np.ndarray] = field(default_factory=list)
    wrench_estimate: list[np.ndarray] = field(default_factory=list)
    tool_force: list[float] = field(default_factory=list)
    desired_contact_force: list[float] = field(default_factory=list)
    #: Walls with a gap (``config.walls``): contact with them in each period, the
    #: smallest clearance (m) and whether the load's centre is past them.
    wall_contact: list[bool] = field(default_factory=list)
    wall_clearance: list[float] = field(default_factory=list)
    load_past_walls: list[bool] = field(default_factory=list)
    crashed: bool = False
    crash_time: float | None = None
    crash_reason: str | None = None
    #: When the episode's first agent fault starts (s), or None without faults.
    fault_time_s: float | None = None
    #: The live team's margins where a quadrotor is lost (None otherwise).
    lost_quadrotor: LostQuadrotorRecorder | None = None
    #: Whether the scenario is a recovery from a harsh start (``task.harsh_start``).
    recovery: bool = False

    def record(self, env: Any, info: dict[str, Any]) -> None:
        """Append the state after one step (true state, not the measurement)."""
        u = env.unwrapped
        if not self.time and u.faults.episode:
            from multilift.envs.models.faults import first_fault_time

            self.fault_time_s = first_fault_time(u.faults.episode)
            self.lost_quadrotor = LostQuadrotorRecorder.for_env(u)
        if not self.time:
            self.recovery = u.scenario.task.harsh_start is not None
        if self.lost_quadrotor is not None:
            self.lost_quadrotor.record(u, info["time"])
        q = u.true_coordinates()
        ref = u.reference()
        err = wrap_angles(ref.pos - q, self.angle_mask)
        self.time.append(info["time"])
        self.position_error.append(info["position_error_m"])
        self.coordinate_error.append(err)
        self.reference.append(ref.pos.copy())
        self.actual.append(ref.pos - err)  # angles unwrapped next to the reference
        self.capacity_margin.append(info.get("capacity_margin", np.nan))
        self.tension.append(np.asarray(info["cable_tension"]))
        self.thrust_norm.append(np.linalg.norm(info["thrust"], axis=1))
        self.saturated.append(bool(info["saturated"]))
        if "eq_norm" in info:
            self.eq_norm.append(float(info["eq_norm"]))
            self.w_norm.append(float(info["w_norm"]))
        if "delta2_now" in info:
            if self.planned_bounds is None:
                self.planned_bounds = planned_hinf_bounds(u)
            self.delta2.append(float(info["delta2_now"]))
            self.iota2.append(float(info["iota2_now"]))
            self.rho2.append(float(info["rho2_now"]))
        if "v_ref" in info:
            self.v_ref.append(np.array(info["v_ref"], dtype=float))
        if "v_r" in info:
            self.v_r.append(np.array(info["v_r"], dtype=float))
        if "tool_force" in info:
            self.tool_force.append(float(info["tool_force"]))
        if "wall_contact" in info:
            self.wall_contact.append(bool(info["wall_contact"]))
            self.wall_clearance.append(float(info["wall_clearance_m"]))
            self.load_past_walls.append(bool(info["load_past_walls"]))
        if "wrench_estimate" in info:
            self.external_wrench.append(np.array(info["external_wrench"], dtype=float))
            self.wrench_estimate.append(np.array(info["wrench_estimate"], dtype=float))
            self.desired_contact_force.append(float(info["desired_contact_force_n"]))

    def mark_crash(self, time: float, reason: str | None = None) -> None:
        """The episode terminated at ``time`` (s) for ``reason`` (``info["termination"]``)."""
        self.crashed, self.crash_time, self.crash_reason = True, time, reason

    def failure_reason(self, rms_position_m: float | None) -> str | None:
        """Why the run is not a success (``None`` if it is): the criterion that failed.

        Args:
            rms_position_m: The run's RMS load position error (m).
        """
        if self.crashed:
            return crash_text(self.crash_reason, self.crash_time)
        if self.lost_quadrotor is not None:  # success is survival (no crash)
            return None
        if rms_position_m is None:
            return "no load position recorded"
        if rms_position_m >= SUCCESS_RMS_POSITION_M:
            return (f"RMS load error {rms_position_m * 1e3:.0f} mm >= "
                    f"{SUCCESS_RMS_POSITION_M * 1e3:.0f} mm")
        return None

    def metrics(self) -> dict[str, Any]:
        """Reduce the series to the named metrics."""
        t = np.asarray(self.time)
        dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
        pos = np.asarray(self.position_error)
        err = np.asarray(self.coordinate_error)
        tension = np.asarray(self.tension)
        gamma = np.asarray(self.capacity_margin, dtype=float)
        angles = np.rad2deg(err[:, self.angle_mask]) if err.size else np.zeros((0, 0))
        if self.rigid_load:
            attitude = angles[:, :3]
            cable_angles = angles[:, 3:]
        else:
            attitude, cable_angles = None, angles
        slack = tension < SLACK_TENSION_N
        slack_events = int(np.sum(slack[1:] & ~slack[:-1])) if tension.shape[0] > 1 else 0
        rms_pos = _rms(pos)
        after = None if self.fault_time_s is None else t >= self.fault_time_s - 1e-9
        l2_gain = self.l2_gain_max(skip_s=1.0)
        return {
            "rms_position_error_m": rms_pos,
            "max_position_error_m": float(np.max(pos)) if pos.size else None,
            "rms_attitude_error_deg": None if attitude is None else _rms_vec(attitude),
            "rms_angle_error_deg": _rms_vec(cable_angles),
            "min_capacity_margin": _finite_min(gamma),
            # Agent faults (scenario.faults): the load error and margin from the first
            # fault's start on (None without faults, or if the run ended before it).
            "fault_time_s": self.fault_time_s,
            "rms_position_error_after_fault_m": None if after is None else _rms(pos[after]),
            "min_capacity_margin_after_fault": None if after is None else _finite_min(
                gamma[after]),
            "time_below_zero_margin_s": float(np.sum(gamma < 0) * dt) if gamma.size else None,
            "thrust_saturation_fraction": (
                float(np.mean(self.saturated)) if self.saturated else None
            ),
            "min_tension_n": float(np.min(tension)) if tension.size else None,
            "slack_events": slack_events,
            "effort": (
                float(np.mean(np.sum(self.thrust_norm, axis=1))) if self.thrust_norm else None
            ),
            # A run that loses a quadrotor succeeds if it survives (no crash).
            "success": self.failure_reason(rms_pos) is None,
            "crashed": self.crashed,
            "crash_time_s": self.crash_time,
            "crash_reason": self.crash_reason,
            "failure_reason": self.failure_reason(rms_pos),
            # Finite-horizon L2 gain sqrt(int |e_q|^2 / int |w|^2), maximised over t >= 1 s
            # (see l2_gain_max), not an H-infinity norm: "hinf_ratio_max" is the historical
            # key, "l2_gain_after_1s" the same value under the name that says what it is.
            "hinf_ratio_max": l2_gain,
            "l2_gain_after_1s": l2_gain,
            **self.wrench_metrics(),
            **(dict.fromkeys(LOST_QUADROTOR_KEYS) if self.lost_quadrotor is None
               else self.lost_quadrotor.metrics()),
            "duration_s": float(t[-1]) if t.size else 0.0,
            **self.condition_metrics(),
            **self.recovery_metrics(),
            # Last: with walls, "success" and "failure_reason" are the passage's.
            **self.wall_metrics(),
        }

    def recovery_metrics(self) -> dict[str, Any]:
        """A recovery scenario's metrics (:mod:`multilift.evaluation.recovery`).

        ``recovered``, ``recovery_time_s``, ``final_max_position_error_m`` and
        ``final_max_attitude_error_deg``, all ``None`` outside a recovery scenario; in one
        (``task.harsh_start``) ``success`` is ``recovered`` and ``failure_reason`` says
        why not (the crash, or the largest errors over the final window).
        """
        keys = ("recovered", "recovery_time_s", "final_max_position_error_m",
                "final_max_attitude_error_deg")
        if not self.recovery:
            return dict.fromkeys(keys)
        attitude = None
        if self.rigid_load and self.reference:
            eta = np.flatnonzero(self.angle_mask)[:3]  # a rigid load's attitude comes first
            attitude = attitude_error_deg(np.asarray(self.reference)[:, eta],
                                          np.asarray(self.actual)[:, eta])
        out = recovery_metrics(np.asarray(self.time), np.asarray(self.position_error),
                               attitude, self.crashed)
        reason = (crash_text(self.crash_reason, self.crash_time) if self.crashed
                  else off_target_text(out))
        return {**out, "success": out["recovered"], "failure_reason": reason}

    def wrench_metrics(self) -> dict[str, Any]:
        """The FPR's wrench-estimation and contact-force errors (None where not recorded).

        ``wrench_estimation_error`` (N): RMS over the run of |F_hat - F|, the force part of
        the observer's estimate against the true wrench on the platform;
        ``wrench_estimation_error_torque_n_m`` the same for the torque (world frame);
        ``rms_contact_force_error_n``: RMS of (contact force - desired push) over the
        second half of a run that asks for a push (N), with ``mean_contact_force_n``.
        """
        out: dict[str, Any] = {"wrench_estimation_error": None,
                               "wrench_estimation_error_torque_n_m": None,
                               "rms_contact_force_error_n": None, "mean_contact_force_n": None}
        if self.wrench_estimate:
            err = np.asarray(self.wrench_estimate) - np.asarray(self.external_wrench)
            out["wrench_estimation_error"] = _rms(np.linalg.norm(err[:, :3], axis=1))
            out["wrench_estimation_error_torque_n_m"] = _rms(np.linalg.norm(err[:, 3:],
                                                                            axis=1))
        desired = np.asarray(self.desired_contact_force)
        if desired.size and self.tool_force and np.any(desired > 0):
            half = len(self.tool_force) // 2
            force = np.asarray(self.tool_force)[half:]
            out["rms_contact_force_error_n"] = _rms(force - desired[half:])
            out["mean_contact_force_n"] = float(np.mean(force))
        return out

    def wall_metrics(self) -> dict[str, Any]:
        """The fly-through's metrics (scene with walls); ``None`` without walls.

        ``wall_contacts``: the control periods that end with a contact between a wall and
        a quadrotor, cable or the load; ``min_wall_clearance_m``: the smallest clearance
        over the run (m); ``passed_walls``: the load's centre ends past the walls. With
        walls, ``success`` is passing them with no contact and no crash (the tracking
        error does not count), and ``failure_reason`` says which of these failed.
        """
        if not self.wall_contact:
            return {"wall_contacts": None, "min_wall_clearance_m": None, "passed_walls": None}
        contacts = int(np.sum(self.wall_contact))
        passed = self.load_past_walls[-1]
        reason = (crash_text(self.crash_reason, self.crash_time) if self.crashed
                  else f"{contacts} periods in contact with the walls" if contacts
                  else None if passed else "the load did not pass the walls")
        return {"wall_contacts": contacts,
                "min_wall_clearance_m": float(np.min(self.wall_clearance)),
                "passed_walls": passed, "success": reason is None, "failure_reason": reason}

    def condition_metrics(self, margin: float | None = None) -> dict[str, Any]:
        """Conditions (12)-(14) of Theorem 1 along the run, against the planned bounds.

        ``delta2_max`` = max_t ||dJ^T dJ||, ``iota2_min`` = min_t lambda_min(J^T J) and
        ``rho2_max`` = max_t ||J_dot^T J_dot|| (1/s^2) are taken at the true state;
        ``planned_delta2``, ``planned_iota2``, ``planned_rho2`` are the extremes along the
        planned trajectory (:func:`planned_hinf_bounds`). (21) asks for bounds strictly
        looser than those extremes, and the flown q, q_dot are not the planned ones, so
        the bounds of the verdicts are loosened by ``margin`` (default
        :data:`BOUND_MARGIN`): ``condition_12_ok`` is delta2_max <= (1 + margin)
        planned_delta2, ``condition_13_ok`` iota2_min >= planned_iota2 / (1 + margin),
        ``condition_14_ok`` rho2_max <= (1 + margin) planned_rho2. All ``None`` where
        the system reports no such terms (ACTS).
        """
        keys = ("delta2_max", "iota2_min", "rho2_max", "planned_delta2", "planned_iota2",
                "planned_rho2", "condition_12_ok", "condition_13_ok", "condition_14_ok")
        if not self.delta2 or self.planned_bounds is None:
            return dict.fromkeys(keys)
        loose = 1.0 + (BOUND_MARGIN if margin is None else margin)
        run = (max(self.delta2), min(self.iota2), max(self.rho2))
        plan = self.planned_bounds
        ok = (run[0] <= loose * plan[0], run[1] >= plan[1] / loose, run[2] <= loose * plan[2])
        return dict(zip(keys, (*run, *plan, *ok), strict=True))

    def l2_gain_max(self, skip_s: float = 1.0) -> float | None:
        """The finite-horizon L2 gain of the run, maximised over t >= t_0 + skip_s.

        max_t sqrt(int_0^t |e_q|^2 / int_0^t |w|^2), from the disturbance w of (11) to the
        configuration error e_q of the recorded run, measured on this one signal w and
        horizon: not the closed loop's induced L2 (H-infinity) gain, which is the supremum
        of such ratios over all w (for a run starting at e_q = 0 this ratio is at most
        that). Theorem 1 of the Fly-Crane paper bounds it by gamma (eq. (15) read in the
        L2 sense of its proof, eq. (30)). The first ``skip_s`` seconds are left out of
        the maximum (not of the integrals), where both integrals are near zero and their
        ratio is noise. It is reported as ``l2_gain_after_1s`` (and, under its historical
        name, ``hinf_ratio_max``) with the default ``skip_s`` = 1 s.
        """
        if not self.eq_norm:
            return None
        t = np.asarray(self.time)
        e2 = np.cumsum(np.square(self.eq_norm))
        w2 = np.cumsum(np.square(self.w_norm))
        ok = (t >= t[0] + skip_s) & (w2 > 0)
        return float(np.max(np.sqrt(e2[ok] / w2[ok]))) if np.any(ok) else None


def planned_hinf_bounds(env: Any, step_s: float = 0.02) -> tuple[float, float, float]:
    """(delta^2, iota^2, rho^2) of (21) along a Fly-Crane env's planned trajectory.

    The reference q_d(t), q_dot_d(t) is sampled every ``step_s`` over the task's
    duration; J and J_dot are the simulated system's (``env.true_model``), J_hat the
    controller's (``env.nominal_model``): see
    :func:`multilift.controllers.hinf_bounds.trajectory_bounds`.
    """
    from multilift.controllers.hinf_bounds import trajectory_bounds

    times = np.arange(0.0, env.scenario.task.duration_s + 1e-9, step_s)
    refs = [env.trajectory(float(t)) for t in times]
    bounds = trajectory_bounds(
        env.true_model, env.nominal_model, np.array([r.pos for r in refs]),
        np.array([r.vel for r in refs]),
    )
    return bounds.delta2, bounds.iota2, bounds.rho2


def _rms(x: np.ndarray) -> float | None:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else None


def _rms_vec(x: np.ndarray | None) -> float | None:
    """RMS over time of the Euclidean norm of each row."""
    if x is None or x.size == 0:
        return None
    return float(np.sqrt(np.mean(np.sum(np.square(x), axis=1))))


def _finite_min(x: np.ndarray) -> float | None:
    finite = x[np.isfinite(x)]
    return float(np.min(finite)) if finite.size else None
