"""Agent faults of a scenario and their time windows (pure numpy).

Declared in a scenario's ``faults`` (:class:`~multilift.envs.core.scenario.FaultConfig`):

- ``motor``: quadrotor ``quadrotor``'s rotors give ``thrust_scale`` times the thrust (and
  drag torque) they are commanded, from ``start_time_s`` (until ``end_time_s``, or for
  good): its actuator gears in this copy's MjModel are scaled, which the step kernel's
  physics reads and its onboard loops do not know (a weakened motor; 0 is a failed
  quadrotor). Applied by :class:`multilift.envs.core.faults.FaultSchedule` before each
  step, over the scales drawn at reset (domain randomisation), undone at the next reset.
- ``comm``: every link to and from quadrotor ``quadrotor`` is lost in the window (all
  links with ``quadrotor: null``); :func:`comm_lost` gives the (n, n) mask of lost
  links at a time, read by the decentralized baselines and the multi-agent envs.
- ``sensor``: what quadrotor ``quadrotor`` measures of its own position is biased by
  ``position_bias_m`` (m, world frame) in the window; :func:`sensor_bias` gives the
  (n, 3) biases at a time, added to each agent's own measurement by the decentralized
  baselines.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def active(fault: Any, time: float) -> bool:
    """Whether ``fault`` is on at ``time`` (s): from its start, until its end if it has one."""
    end = fault.end_time_s
    return fault.start_time_s - 1e-12 <= time and (end is None or time < end - 1e-12)


def first_fault_time(faults: Any) -> float | None:
    """When the scenario's first fault starts (s), or None without faults."""
    return min((f.start_time_s for f in faults), default=None)


def comm_lost(faults: Any, n: int, time: float) -> NDArray[np.bool_]:
    """Links lost at ``time`` by ``comm`` faults: (n receivers, n senders) mask."""
    lost = np.zeros((n, n), dtype=bool)
    for f in faults:
        if f.kind == "comm" and active(f, time):
            if f.quadrotor is None:
                lost[:] = True
            else:
                lost[f.quadrotor, :] = lost[:, f.quadrotor] = True
    return lost


def sensor_bias(faults: Any, n: int, time: float) -> FloatArray:
    """Bias (n, 3) of each quadrotor's measurement of its own position at ``time`` (m)."""
    bias = np.zeros((n, 3))
    for f in faults:
        if f.kind == "sensor" and active(f, time) and f.quadrotor is not None:
            bias[f.quadrotor] += np.asarray(f.position_bias_m, dtype=float)
    return bias
