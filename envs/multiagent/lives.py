"""Which agents of N teams are still alive: an agent that fails alone leaves its team.

A quadrotor is lost when a scenario's motor fault
(:mod:`~multilift.envs.models.faults`) scales its thrust to zero: from the control period
in which the fault starts, its agent terminates (``info["agent_termination_code"]`` is
:data:`~multilift.envs.core.termination.TERMINATION_CODES` ``["agent:motor_lost"]``) while
the team goes on: the physics continues with the dead quadrotor hanging on its cable, and
its action is ignored (replaced by the trim, a zero action) until the team's episode ends.
A weakened motor (``thrust_scale`` > 0) does not end its agent.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from multilift.envs.core.termination import termination_code

BoolArray = NDArray[np.bool_]
#: ``info["agent_termination_code"]`` of a lost quadrotor's agent.
MOTOR_LOST = termination_code("agent:motor_lost")


class AgentLives:
    """Alive masks (N, n) of the agents of N copies of one team env.

    Args:
        envs: The copies (each with its :class:`~multilift.envs.core.faults.FaultSchedule`,
            ``faults``; an env without one, the bearing formation, never loses an agent).
        n: Agents per team.
    """

    def __init__(self, envs: list[Any], n: int) -> None:
        self.envs, self.n = envs, n
        #: Whether each copy's scenario can lose a quadrotor (a motor fault to zero).
        self._can_lose = any(f.thrust_scale == 0.0 for f in getattr(
            getattr(envs[0], "faults", None), "motor", ()))
        #: Alive agents (N, n).
        self.alive: BoolArray = np.ones((len(envs), n), dtype=bool)
        #: Why each dead agent ended (N, n): 0 while alive.
        self.codes = np.zeros((len(envs), n), dtype=np.int64)

    def reset(self, rows: NDArray[np.int64] | None = None) -> None:
        """Every agent of copies ``rows`` (``None``: all) is alive again."""
        index = slice(None) if rows is None else rows
        self.alive[index] = True
        self.codes[index] = 0

    def ignore_dead(self, actions: NDArray[np.float64]) -> NDArray[np.float64]:
        """Actions (N, n, width) with the dead agents' rows set to the trim (zero), a copy."""
        out = np.array(actions, dtype=float)
        out[~self.alive] = 0.0
        return out

    def update(self, rows: NDArray[np.int64]) -> BoolArray:
        """Kill the agents of copies ``rows`` whose quadrotor is lost now; the new deaths.

        Call after the step (the faults of the period were applied before it).

        Returns:
            (N, n) mask of the agents that died in this step.
        """
        died = np.zeros_like(self.alive)
        if not self._can_lose:
            return died
        for e in rows.tolist():
            lost = self.envs[e].faults.thrust_scales == 0.0
            died[e] = lost & self.alive[e]
        self.alive &= ~died
        self.codes[died] = MOTOR_LOST
        return died
