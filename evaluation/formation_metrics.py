"""Per-run metrics of a bearing formation (``multilift bench --systems formation``).

- ``convergence_time_s``: first time the RMS bearing error per edge of the true state
  falls below ``task.converged_bearing_error`` (``None`` if never);
- ``final_bearing_error``: that error at the end of the run (dimensionless, about rad);
- ``fov_violations``: control periods in which at least one sensing edge's true bearing
  lies outside its observer's camera cone (``None`` without a field of view);
- ``min_distance_m``: smallest centre distance between two agents over the run, m;
- ``min_obstacle_clearance_m``: smallest distance from an agent's centre to an obstacle's
  surface, m (``None`` without obstacles);
- ``effort``: mean over the run of sum_i |v*_i|^2 (m^2/s^2) plus |r*_i|^2 (rad^2/s^2),
  the commands' energy;
- ``min_rigidity_singular_value``: smallest, over the run, of the bearing rigidity
  matrix's smallest non-trivial singular value sigma_(4n-5) at the true state
  (:func:`~multilift.envs.models.bearing.rigidity_singular_value`; 1/m and 1/rad, the
  units of B): near zero, the team passed near a configuration where the graph loses
  infinitesimal bearing rigidity (a singularity);
- ``rms_manoeuvre_error_m_s``: RMS, from the manoeuvre's start, of the team's kernel
  motion minus the manoeuvre (``None`` without a manoeuvre);
- ``success``: not crashed, converged, the final error below the threshold, no two
  agents closer than ``safety_distance_m`` and no field-of-view violation (starts are
  drawn inside the field of view); ``crashed``, ``crash_time_s``; ``thrust_saturation_fraction``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from multilift.envs.models.bearing import rigidity_singular_value
from multilift.evaluation.metrics import crash_text


@dataclass
class FormationRecorder:
    """Time series of one formation episode (what :func:`fly_episode` records)."""

    threshold: float
    safety_distance: float
    has_fov: bool
    has_obstacles: bool
    manoeuvre_start_s: float | None
    time: list[float] = field(default_factory=list)
    bearing_error: list[float] = field(default_factory=list)
    out_of_view: list[int] = field(default_factory=list)
    min_distance: list[float] = field(default_factory=list)
    obstacle_clearance: list[float] = field(default_factory=list)
    effort: list[float] = field(default_factory=list)
    manoeuvre_error: list[float] = field(default_factory=list)
    saturated: list[bool] = field(default_factory=list)
    positions: list[np.ndarray] = field(default_factory=list)
    rigidity: list[float] = field(default_factory=list)
    crashed: bool = False
    crash_time: float | None = None
    crash_reason: str | None = None

    @classmethod
    def for_env(cls, env: Any) -> FormationRecorder:
        """A recorder for the (unwrapped) formation env ``env``."""
        cfg = env.config
        man = cfg.task.manoeuvre
        return cls(cfg.task.converged_bearing_error, cfg.safety_distance_m,
                   cfg.sensing.fov_half_angle_deg is not None, bool(cfg.obstacles),
                   None if man is None else man.start_time_s)

    def record(self, env: Any, info: dict[str, Any]) -> None:
        """Append one control period's ``info``."""
        cmd = np.asarray(info["command"])
        self.time.append(info["time"])
        self.bearing_error.append(info["bearing_error"])
        self.out_of_view.append(int(info["out_of_view"]))
        self.min_distance.append(info["min_distance_m"])
        self.obstacle_clearance.append(info["min_obstacle_clearance_m"])
        self.effort.append(float(np.sum(cmd * cmd)))
        self.manoeuvre_error.append(info["manoeuvre_error"])
        self.saturated.append(bool(info["saturated"]))
        state = env.unwrapped.physical_state()
        self.positions.append(state["quad_pos"])
        try:
            self.rigidity.append(rigidity_singular_value(state["quad_pos"], state["yaw"],
                                                         env.unwrapped.formation.edges))
        except ValueError:  # coincident agents or a diverged state: a crash already
            pass

    def mark_crash(self, time: float, reason: str | None = None) -> None:
        """Note the crash time (s) and its reason (``info["termination"]``)."""
        self.crashed, self.crash_time, self.crash_reason = True, time, reason

    def failure_reason(self, convergence_time_s: float | None, final: float | None,
                       min_distance_m: float | None, fov_violations: int) -> str | None:
        """Why the run is not a success (``None`` if it is): the criteria that failed."""
        if self.crashed:
            return crash_text(self.crash_reason, self.crash_time)
        why = []
        if convergence_time_s is None or final is None or final >= self.threshold:
            state = "never converged" if convergence_time_s is None else "diverged again"
            final_text = "-" if final is None else f"{final:.3g}"
            why.append(f"{state} (final bearing error {final_text} >= {self.threshold:g})")
        if min_distance_m is None or min_distance_m < self.safety_distance:
            dist = "-" if min_distance_m is None else f"{min_distance_m * 1e3:.0f}"
            why.append(f"agents {dist} mm apart < {self.safety_distance * 1e3:.0f} mm")
        if fov_violations:
            why.append(f"{fov_violations} periods out of the field of view")
        return "; ".join(why) or None

    def metrics(self) -> dict[str, Any]:
        """The run's metrics (README.md, "Bearing formations")."""
        t = np.asarray(self.time)
        err = np.asarray(self.bearing_error)
        below = np.flatnonzero(err < self.threshold)
        conv = float(t[below[0]]) if below.size else None
        oov = np.asarray(self.out_of_view)
        man = None
        if self.manoeuvre_start_s is not None:
            sel = t >= self.manoeuvre_start_s
            man = float(np.sqrt(np.mean(np.square(np.asarray(self.manoeuvre_error)[sel])))) \
                if sel.any() else None
        min_dist = float(np.min(self.min_distance)) if self.min_distance else None
        final = float(err[-1]) if err.size else None
        return {
            "convergence_time_s": conv,
            "final_bearing_error": final,
            "fov_violations": int(np.sum(oov > 0)) if self.has_fov else None,
            "min_distance_m": min_dist,
            "min_obstacle_clearance_m": float(np.min(self.obstacle_clearance))
            if self.has_obstacles and self.obstacle_clearance else None,
            "effort": float(np.mean(self.effort)) if self.effort else None,
            "min_rigidity_singular_value": float(np.min(self.rigidity))
            if self.rigidity else None,
            "rms_manoeuvre_error_m_s": man,
            "thrust_saturation_fraction": float(np.mean(self.saturated))
            if self.saturated else None,
            "success": bool(not self.crashed and conv is not None and final is not None
                            and final < self.threshold and min_dist is not None
                            and min_dist >= self.safety_distance
                            and not np.any(oov > 0)),
            "crashed": self.crashed,
            "crash_time_s": self.crash_time,
            "crash_reason": self.crash_reason,
            "failure_reason": self.failure_reason(conv, final, min_dist, int(np.sum(oov > 0))),
        }
