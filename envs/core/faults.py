"""The motor faults of a scenario, applied to an env's actuator gears.

See :mod:`multilift.envs.models.faults` for the fault kinds and their windows. A fault
with ``random`` has its start time and quadrotor drawn at each reset from the env's
generator (:attr:`FaultSchedule.episode` holds the drawn faults).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from multilift.envs.models.faults import active

FloatArray = NDArray[np.float64]


class FaultSchedule:
    """The motor faults of one env: its actuator gears over the episode.

    Args:
        env: A ``TeamEnv`` (its scenario's ``faults``, simulation and quadrotors).
    """

    def __init__(self, env: Any) -> None:
        self.env = env
        #: This episode's faults, with the drawn start times and quadrotors.
        self.episode: tuple[Any, ...] = tuple(env.scenario.faults)
        self.motor = [f for f in self.episode if f.kind == "motor"]
        n = env.truth.n
        for f in env.scenario.faults:
            if f.quadrotor is not None and f.quadrotor >= n:
                raise ValueError(f"fault of quadrotor {f.quadrotor}: the team has {n} "
                                 f"(0..{n - 1})")
            drawn = f.random is not None and f.random.quadrotor
            if f.kind in ("motor", "sensor") and f.quadrotor is None and not drawn:
                raise ValueError(f"a {f.kind} fault needs the quadrotor it hits")
        if self.motor and env.fidelity == "analytic":
            raise ValueError("motor faults scale MuJoCo actuator gears: use fidelity="
                             "'rigid_body' or 'ideal_thrust' (the analytic backend has none)")
        names = ([] if not self.motor else
                 [env.sim.model.actuator(j).name for j in range(env.sim.model.nu)])
        #: Actuator indices of each quadrotor (with motor faults).
        self.actuators = [np.array([j for j, a in enumerate(names) if a.startswith(f"quad{i}/")],
                                   dtype=np.int64) for i in range(n)]
        self._gear: FloatArray | None = None
        self._scale = np.ones(n)

    def reset(self) -> None:
        """Draw this episode's random faults; keep its gears (before any fault)."""
        self._draw()
        if not self.motor:
            return
        if not self.env.scenario.randomization.active:  # else drawn afresh at this reset
            self.env.sim.set_physical_scales()  # undo the last episode's faults
        self._gear = self.env.sim.model.actuator_gear.copy()
        self._scale[:] = 1.0

    def apply(self) -> None:
        """Set the gears of the faults active at the simulation's present time."""
        if not self.motor or self._gear is None:
            return
        scale = np.ones_like(self._scale)
        time = self.env.sim.time
        for f in self.motor:
            if active(f, time):
                scale[f.quadrotor] *= f.thrust_scale
        if np.array_equal(scale, self._scale):
            return
        self._scale = scale
        gear = self.env.sim.model.actuator_gear
        for i, rows in enumerate(self.actuators):
            gear[rows] = self._gear[rows] * scale[i]

    def _draw(self) -> None:
        """Draw the start and quadrotor of each ``random`` fault from the env's generator."""
        faults = self.env.scenario.faults
        if not any(f.random is not None for f in faults):
            return
        rng, drawn = self.env.np_random, []
        for f in faults:
            update: dict[str, Any] = {}
            if f.random is not None and f.random.start_time_s is not None:
                update["start_time_s"] = float(rng.uniform(*f.random.start_time_s))
            if f.random is not None and f.random.quadrotor:
                update["quadrotor"] = int(rng.integers(self.env.truth.n))
            drawn.append(f.model_copy(update=update) if update else f)
        self.episode = tuple(drawn)
        self.motor = [f for f in self.episode if f.kind == "motor"]

    @property
    def thrust_scales(self) -> FloatArray:
        """Each quadrotor's present thrust scale (n,)."""
        return self._scale.copy()

    @property
    def lost(self) -> NDArray[np.bool_]:
        """The quadrotors whose motors have failed now, thrust scale 0 (n,).

        What each quadrotor's onboard failure flag reports; the multi-agent envs end a lost
        quadrotor's agent on it, and the bench tells informed baselines through it.
        """
        return self._scale == 0.0
