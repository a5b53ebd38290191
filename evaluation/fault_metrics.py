"""Metrics of an episode in which a quadrotor is lost (a motor fault to zero thrust).

For a point-load team of four or more with one cable each
(:mod:`multilift.envs.models.lost_quadrotor`), :class:`LostQuadrotorRecorder` gives each
results row:

- ``fault_quadrotor``: the index of the quadrotor lost (drawn per episode or fixed);
- ``gamma_after_fault_static_n``: the live team's capacity margin (N) with the failed
  quadrotor hanging at rest below the load, its cables spread evenly, computed before
  the flight from the true model; ``gamma_after_fault_home_shape_n`` the same at the home
  shape (the live cables at their home azimuths);
- ``min_gamma_after_fault_n``: the minimum over the flight after the fault of the live
  team's margin at the flown state (true positions, with the failed cable's flown
  tension along its flown direction as the external force; quasi-static: the load's
  acceleration is not counted), N; periods whose margin is not finite (no tension within
  the thrust limits) are left out, as for ``min_capacity_margin``.

Other runs give ``None`` for each.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from multilift.envs.models.lost_quadrotor import live_margin, static_margin_after_loss

#: The keys :meth:`LostQuadrotorRecorder.metrics` gives (``None`` each without a lost one).
LOST_QUADROTOR_KEYS = ("fault_quadrotor", "gamma_after_fault_static_n",
                       "gamma_after_fault_home_shape_n", "min_gamma_after_fault_n")


def lost_quadrotor_fault(env: Any) -> Any | None:
    """The episode's first fault that cuts a quadrotor's thrust to zero, or ``None``."""
    return next((f for f in env.faults.episode
                 if f.kind == "motor" and f.thrust_scale == 0.0), None)


@dataclass
class LostQuadrotorRecorder:
    """The margin of the live team along one episode (see the module docstring).

    Attributes:
        lost: Index of the lost quadrotor.
        fault_time_s: When its motors fail (s).
        static_n: Gamma before the flight, live cables spread evenly (N).
        home_shape_n: Gamma before the flight at the home shape (N).
        gamma: The flown margin of each period after the fault (N).
    """

    lost: int
    fault_time_s: float
    static_n: float
    home_shape_n: float
    gamma: list[float] = field(default_factory=list)

    @classmethod
    def for_env(cls, env: Any) -> LostQuadrotorRecorder | None:
        """The recorder of an env's episode (after its reset), or ``None`` without a loss.

        ``None`` too where the team is not a point load of four or more, one cable each.
        """
        fault = lost_quadrotor_fault(env)
        truth = env.truth
        if fault is None or truth.d != 3 or truth.m != truth.n or truth.n < 4:
            return None
        home = np.asarray(env.home, dtype=float)
        azimuths, angles = home[3::2], home[4::2]
        lost = int(fault.quadrotor)
        return cls(lost, float(fault.start_time_s),
                   static_margin_after_loss(truth, azimuths, angles, lost, respread=True),
                   static_margin_after_loss(truth, azimuths, angles, lost, respread=False))

    def record(self, env: Any, time: float) -> None:
        """Add the flown margin of the present state, from the fault's start on."""
        if time < self.fault_time_s - 1e-9:
            return
        state = env.physical_state()
        u = env.truth.cable_directions(state["quad_pos"], state["load_pos"])
        dead = float(state["cable_tension"][self.lost]) * u[self.lost]
        self.gamma.append(live_margin(env.truth, self.lost, np.delete(u, self.lost, axis=0),
                                      dead))

    def metrics(self) -> dict[str, Any]:
        """The row's lost-quadrotor metrics (:data:`LOST_QUADROTOR_KEYS`)."""
        finite = [g for g in self.gamma if np.isfinite(g)]
        return dict(zip(LOST_QUADROTOR_KEYS, (
            self.lost, self.static_n, self.home_shape_n,
            float(min(finite)) if finite else None), strict=True))
