"""What the multi-agent envs add to N copies of a single env: local views, links, rewards.

:class:`TeamAdapter` is shared by the PettingZoo env (N = 1) and the batched multi-agent
env (N copies): it turns the step kernel's team observations into local ones
(:class:`~multilift.envs.multiagent.observations.LocalObservation`), runs the
communication links (:class:`~multilift.envs.models.communication.CommunicationChannel`)
and splits the team reward (:mod:`~multilift.envs.multiagent.rewards`).

Drops are drawn before the step, from each copy's own seeded ``np_random`` (only when
``drop_rate > 0``, so that without drops the generator's stream is the single env's):
one (n, n) draw per period, before the measurement noise of that period.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from multilift.envs.models.communication import CommunicationChannel, check_communication
from multilift.envs.models.faults import comm_lost
from multilift.envs.multiagent.observations import LocalObservation, OwnBlocks
from multilift.envs.multiagent.registry import MultiAgentSystem
from multilift.envs.multiagent.rewards import agent_rewards, check_reward_mix


class TeamAdapter:
    """Local observations, communication and rewards of N copies of one team env.

    Args:
        envs: The copies (single-agent envs of one system, one set of arguments).
        system: The system's coordinate split.
        communication: ``{"neighbours": bool, "delay_steps": k, "drop_rate": p}`` or None.
        reward_mix: beta of :mod:`~multilift.envs.multiagent.rewards`.
    """

    def __init__(self, envs: list[Any], system: MultiAgentSystem, communication: Any = None,
                 reward_mix: float = 0.0) -> None:
        first = envs[0]
        self.envs, self.num, self.n = envs, len(envs), first.action_map.n
        self.width = first.action_map.width
        self.communication = check_communication(communication)
        self.reward_mix = check_reward_mix(reward_mix)
        self._effort_width = first.reward_widths["effort"]
        self.local: LocalObservation | OwnBlocks = (
            OwnBlocks(first, self.communication["neighbours"]) if system.local == "own_blocks"
            else LocalObservation(first, system.load_coordinates_of(first),
                                  system.coordinates_per_agent, self.communication["neighbours"]))
        self.channel = (CommunicationChannel(self.num, self.n, self.local.state_width,
                                             self.communication["delay_steps"],
                                             self.communication["drop_rate"])
                        if self.communication["neighbours"] else None)
        self._draws: NDArray[np.float64] | None = None
        self.agent_observation_space = gym.spaces.Box(self.local.low[0], self.local.high[0],
                                                      dtype=np.float32)
        self.agent_action_space = gym.spaces.Box(-1.0, 1.0, (self.width,), np.float32)

    def draw_drops(self, rows: NDArray[np.int64]) -> None:
        """Draw the coming period's message losses of copies ``rows`` (before their step)."""
        faults = () if self.channel is None else self.envs[0].scenario.faults
        if self.channel is None or (self.channel.drop_rate == 0.0 and not faults):
            self._draws = None
            return
        if self.channel.drop_rate == 0.0:
            draws = np.ones((rows.size, self.n, self.n))
        else:
            draws = np.stack([self.envs[e].np_random.random((self.n, self.n))
                              for e in rows.tolist()]) if rows.size else np.zeros(
                (0, self.n, self.n))
        for r, e in enumerate(rows.tolist()):  # scenario comm faults: links lost
            draws[r, comm_lost(faults, self.n, self.envs[e].sim.time)] = -1.0
        self._draws = draws

    def observe(self, team_obs: NDArray[np.float32], stepped: NDArray[np.int64] | None,
                started: NDArray[np.int64] | None) -> NDArray[np.float32]:
        """Local observations (N, n, d) after copies ``stepped`` stepped, ``started`` reset.

        ``None`` selects every copy (and the other set is then empty).
        """
        if self.channel is not None:
            states = self.local.agent_states(team_obs)
            if started is None or started.size:
                rows = None if started is None else started
                self.channel.reset(states if rows is None else states[rows], rows)
            if stepped is None or stepped.size:
                rows = None if stepped is None else stepped
                self.channel.transmit(states if rows is None else states[rows], self._draws,
                                      rows)
            self._draws = None
        return self.local(team_obs, None if self.channel is None else self.channel.held)

    def rewards(self, team: NDArray[np.float64], actions: NDArray[np.float64],
                crashed: NDArray[np.bool_]) -> NDArray[np.float64]:
        """Per-agent rewards (N, n)."""
        return agent_rewards(team, actions, crashed, self.reward_mix, self._effort_width)
