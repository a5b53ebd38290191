"""Local observations of each agent, gathered from the team's observation (vectorised).

The single env's observation (:meth:`CableTeamEnv.observation_scaling` gives its scale
and bounds) is already measured, scaled and clipped by the step kernel; an agent's
local observation takes from it only what concerns the load and that agent, with the
same scales and bounds (numpy fancy indexing over the whole batch, no Python per copy).
For agent i (L load coordinates, c coordinates per agent, its own c_i):

- the load's terms: e_q, e_qdot and qddot_d of the L load coordinates
  (ACTS: x_p; Fly-Crane: p_L and eta_L; FPR: the platform's p and eta), then the same
  three of its own coordinates c_i (ACTS: phi_i, theta_i of its cable; Fly-Crane: alpha_i
  of its cable pair; FPR: theta_i of its leg);
- its own state: position relative to the load (scaled by the longest cable reach),
  velocity (m/s), the load's velocity relative to it (m/s), and for rigid bodies its
  thrust axis (unit vector);
- the low-passed load position error, when the env has ``integral_time_constant_s``;
- with communication, the other agents' states as received (position relative to the
  load, velocity and, for rigid bodies, thrust axis), senders in the order i+1, ..., i-1
  (mod n), so that the layout is the same for every agent (parameter sharing).

A system without a load (bearing formations) lays its team observation out as one block
per agent, already local (its own state and its own bearings): :class:`OwnBlocks` only
reshapes it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from multilift.envs.core.step_kernel import has_thrust_axes

IntArray = NDArray[np.int64]


class LocalObservation:
    """Index tables that turn team observations (N, D) into local ones (N, n, d).

    Args:
        env: A single-agent ``CableTeamEnv`` (its layout and bounds are read).
        load_coordinates: Number of leading load coordinates L.
        coordinates_per_agent: Own coordinates per agent c.
        neighbours: Append the other agents' received states.
    """

    def __init__(self, env: Any, load_coordinates: int, coordinates_per_agent: int,
                 neighbours: bool = False) -> None:
        k, n = env.angle_mask.size, env.truth.n
        if load_coordinates + n * coordinates_per_agent != k:
            raise ValueError(f"{load_coordinates} load + {n} x {coordinates_per_agent} agent "
                             f"coordinates do not make the env's {k}")
        axes = has_thrust_axes(env.fidelity)
        rel, vel, load_vel = 3 * k, 3 * k + 3 * n, 3 * k + 6 * n
        axis = load_vel + 3
        integral = axis + (3 * n if axes else 0)
        self.n, self.neighbours = n, neighbours
        xyz = np.arange(3)
        gather, minus_rows, states = [], [], []
        for i in range(n):
            coords = list(range(load_coordinates)) + [
                load_coordinates + coordinates_per_agent * i + t
                for t in range(coordinates_per_agent)]
            rows = [block * k + j for block in range(3) for j in coords]
            rows += list(rel + 3 * i + xyz) + list(vel + 3 * i + xyz)
            minus_rows = list(range(len(rows), len(rows) + 3))
            rows += list(load_vel + xyz)  # minus its own velocity: v_L - v_i
            state = list(rel + 3 * i + xyz) + list(vel + 3 * i + xyz)
            if axes:
                rows += list(axis + 3 * i + xyz)
                state += list(axis + 3 * i + xyz)
            if env.integral_time_constant_s is not None:
                rows += list(integral + xyz)
            gather.append(rows)
            states.append(state)
        self.gather: IntArray = np.array(gather, dtype=np.int64)  # (n, d0)
        self.minus_rows = np.array(minus_rows, dtype=np.int64)  # (3,) rows of v_L - v_i
        self.minus: IntArray = vel + 3 * np.arange(n)[:, None] + xyz  # (n, 3)
        self.state_index: IntArray = np.array(states, dtype=np.int64)  # (n, s)
        #: Receiver and sender of each appended block (n, n - 1).
        self.senders = (np.arange(n)[:, None] + np.arange(1, n)) % n
        self.receivers = np.repeat(np.arange(n)[:, None], n - 1, axis=1)
        _, low, high = env.observation_scaling()
        low_l, high_l = low[self.gather], high[self.gather]
        low_l[:, self.minus_rows], high_l[:, self.minus_rows] = -np.inf, np.inf
        if neighbours:
            low_s, high_s = low[self.state_index], high[self.state_index]
            low_l = np.concatenate([low_l, low_s[self.senders].reshape(n, -1)], axis=1)
            high_l = np.concatenate([high_l, high_s[self.senders].reshape(n, -1)], axis=1)
        #: Bounds of each agent's observation (n, d), float32.
        self.low, self.high = low_l.astype(np.float32), high_l.astype(np.float32)
        self.size = self.low.shape[1]

    @property
    def state_width(self) -> int:
        """Length s of one agent's broadcast state."""
        return self.state_index.shape[1]

    def agent_states(self, team_obs: NDArray[np.float32]) -> NDArray[np.float64]:
        """What each agent broadcasts (N, n, s): its entries of the team observation."""
        return team_obs[:, self.state_index].astype(np.float64)

    def __call__(self, team_obs: NDArray[np.float32],
                 held: NDArray[np.float64] | None = None) -> NDArray[np.float32]:
        """Local observations (N, n, d) of team observations (N, D).

        Args:
            team_obs: The single env's observations of N copies.
            held: What each receiver holds of each sender (N, n, n, s); needed with
                neighbours.
        """
        local = team_obs[:, self.gather]
        local[:, :, self.minus_rows] -= team_obs[:, self.minus]
        if not self.neighbours:
            return local
        if held is None:
            raise ValueError("neighbours' states need what the agents received (held)")
        others = held[:, self.receivers, self.senders].reshape(local.shape[0], self.n, -1)
        return np.concatenate([local, others.astype(np.float32)], axis=2)


class OwnBlocks:
    """Local observations of a team observation made of n equal per-agent blocks.

    The interface of :class:`LocalObservation` (no communication: each agent observes only
    its own block).

    Args:
        env: The single-agent env (``n``, ``agent_observation_space``).
        neighbours: Must be false.

    Raises:
        ValueError: if ``neighbours`` is asked for.
    """

    def __init__(self, env: Any, neighbours: bool = False) -> None:
        if neighbours:
            raise ValueError(f"{type(env).__name__}: each agent observes only its own state "
                             "and bearings; communication (neighbours) is not offered")
        self.n, self.neighbours = env.n, False
        space = env.agent_observation_space
        self.low = np.tile(space.low, (self.n, 1)).astype(np.float32)
        self.high = np.tile(space.high, (self.n, 1)).astype(np.float32)
        self.size = self.low.shape[1]

    @property
    def state_width(self) -> int:
        """No broadcast state."""
        return 0

    def agent_states(self, team_obs: NDArray[np.float32]) -> NDArray[np.float64]:
        """Nothing is broadcast (N, n, 0)."""
        return np.zeros((team_obs.shape[0], self.n, 0))

    def __call__(self, team_obs: NDArray[np.float32],
                 held: NDArray[np.float64] | None = None) -> NDArray[np.float32]:
        """Local observations (N, n, d): the blocks of team observations (N, n d)."""
        return team_obs.reshape(team_obs.shape[0], self.n, self.size).copy()
