"""Local observations of each agent, gathered from the team's observation (vectorised).

The single env's observation (its named layout, :meth:`TeamEnv.observation_layout`,
gives the entries, scales, bounds and owners) is already measured, scaled and clipped by
the step kernel; an agent's local observation takes from it, by name and owner, only
what concerns the load and that agent, with the same scales and bounds (numpy fancy
indexing over the whole batch, no Python per copy). For agent i (L load coordinates, c
coordinates per agent, its own c_i; the layout's owners say which are which):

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

IntArray = NDArray[np.int64]


class LocalObservation:
    """Index tables that turn team observations (N, D) into local ones (N, n, d).

    Agent i's view takes the team observation's entries by name and owner
    (:meth:`TeamEnv.observation_layout`): every ``load`` entry, its own block of
    every ``quadrotor`` entry, no ``team`` entry, in the layout's order; an entry
    ``relative_to`` another loses the agent's block of that one. What it broadcasts is
    its block of the :data:`BROADCAST` entries the layout has.

    Args:
        env: A single-agent ``TeamEnv`` (its layout and bounds are read).
        neighbours: Append the other agents' received states.
    """

    #: The entries an agent broadcasts (its own block of each, where the layout has it).
    BROADCAST = ("quad_position", "quad_velocity", "thrust_axis")

    def __init__(self, env: Any, neighbours: bool = False) -> None:
        layout = env.observation_layout()
        n = self.n = layout.n
        self.neighbours = neighbours
        gather, minus, states = [], [], []
        minus_rows: list[int] = []
        for i in range(n):
            rows: list[int] = []
            minus_rows, own_minus = [], []
            for entry in layout.entries:
                if entry.owner == "team":
                    continue
                index = layout.indices(entry.name, i if entry.owner == "quadrotor" else None)
                if entry.relative_to:  # minus the agent's own block of that entry
                    minus_rows += range(len(rows), len(rows) + index.size)
                    own_minus += layout.indices(entry.relative_to, i).tolist()
                rows += index.tolist()
            gather.append(rows)
            minus.append(own_minus)
            states.append(np.concatenate([layout.indices(name, i) for name in self.BROADCAST
                                          if name in layout]))
        self.gather: IntArray = np.array(gather, dtype=np.int64)  # (n, d0)
        #: Positions in a local view of the relative entries, and what they lose (n, r).
        self.minus_rows = np.array(minus_rows, dtype=np.int64)
        self.minus: IntArray = np.array(minus, dtype=np.int64)
        self.state_index: IntArray = np.array(states, dtype=np.int64)  # (n, s)
        #: Receiver and sender of each appended block (n, n - 1).
        self.senders = (np.arange(n)[:, None] + np.arange(1, n)) % n
        self.receivers = np.repeat(np.arange(n)[:, None], n - 1, axis=1)
        _, low, high = layout.scaling()
        low_l, high_l = low[self.gather], high[self.gather]
        low_l[:, self.minus_rows] += low[self.minus]  # a difference of two bounded values
        high_l[:, self.minus_rows] += high[self.minus]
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
