"""What the multi-agent envs add to N copies of a single env: local views, links, rewards.

:class:`TeamAdapter` is shared by the PettingZoo env (N = 1) and the batched multi-agent
env (N copies): it turns the step kernel's team observations into local ones
(:class:`~multilift.envs.multiagent.observations.LocalObservation`), runs the
communication links (:class:`~multilift.envs.models.communication.CommunicationChannel`)
splits the team reward (:mod:`~multilift.envs.multiagent.rewards`), keeps which agents are
alive (:class:`~multilift.envs.multiagent.lives.AgentLives`) and, with ``agent_id``,
appends to each local observation the one-hot of its agent's index (n entries in [0, 1]).

Drops are drawn before the step, from each copy's own seeded ``np_random`` (only when
``drop_rate > 0``, so that without drops the generator's stream is the single env's):
one (n, n) draw per period, before the measurement noise of that period.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from multilift.envs.core.system_spec import SystemSpec
from multilift.envs.models.communication import CommunicationChannel, check_communication
from multilift.envs.models.faults import comm_lost
from multilift.envs.multiagent.lives import AgentLives
from multilift.envs.multiagent.observations import LocalObservation, OwnBlocks
from multilift.envs.multiagent.rewards import (
    agent_rewards,
    check_agent_reward_weights,
    check_reward_mix,
)


class TeamAdapter:
    """Local observations, communication and rewards of N copies of one team env.

    Args:
        envs: The copies (single-agent envs of one system, one set of arguments).
        system: The system (how its local views are made).
        communication: ``{"neighbours": bool, "delay_steps": k, "drop_rate": p}`` or None.
        reward_mix: beta of :mod:`~multilift.envs.multiagent.rewards`.
        agent_reward_weights: The agent's own reward terms' weights (same module).
        agent_id: Append the one-hot of the agent's index to its local observation.

    Raises:
        ValueError: for the ``coordinate`` or ``clearance`` reward term of a system
            without a load (its agents have no named coordinates or relative positions).
    """

    def __init__(self, envs: list[Any], system: SystemSpec, communication: Any = None,
                 reward_mix: float = 0.0, agent_reward_weights: Any = None,
                 agent_id: bool = False) -> None:
        first = envs[0]
        self.envs, self.num, self.n = envs, len(envs), first.action_map.n
        self.width = first.action_map.width
        self.communication = check_communication(communication)
        self.reward_mix = check_reward_mix(reward_mix)
        self.agent_reward_weights = check_agent_reward_weights(agent_reward_weights)
        self.agent_id = bool(agent_id)
        self._effort_width = first.reward_widths["effort"]
        # w_C: the cable teams' angle width; a formation's coarse bearing width.
        self._angle_width = first.reward_widths.get(
            "bearing_coarse" if system.local_views == "own_blocks" else "angle_rad", 1.0)
        self.local: LocalObservation | OwnBlocks = (
            OwnBlocks(first, self.communication["neighbours"]) if system.local_views == "own_blocks"
            else LocalObservation(first, self.communication["neighbours"]))
        self._coordinate_index, self._coordinate_scale, self._coordinate_desired = (
            self._own_coordinates(first, system))
        self._position_index, self._clearance_scale = self._quad_positions(first, system)
        self.lives = AgentLives(envs, self.n)
        self.channel = (CommunicationChannel(self.num, self.n, self.local.state_width,
                                             self.communication["delay_steps"],
                                             self.communication["drop_rate"])
                        if self.communication["neighbours"] else None)
        self._draws: NDArray[np.float64] | None = None
        low, high = self.local.low[0], self.local.high[0]
        if self.agent_id:
            low = np.concatenate([low, np.zeros(self.n, np.float32)])
            high = np.concatenate([high, np.ones(self.n, np.float32)])
        self._eye = np.eye(self.n, dtype=np.float32)
        self.agent_observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.agent_action_space = gym.spaces.Box(-1.0, 1.0, (self.width,), np.float32)

    def _own_coordinates(self, env: Any, system: SystemSpec) -> tuple[
            NDArray[np.int64], NDArray[np.float64], NDArray[np.int64] | None]:
        """Where each agent's own coordinate errors lie in the team observation.

        Returns:
            Their positions (n, c) and scales (c,), and where the error is a difference
            (the bearing formation: measured minus desired bearings, unit vectors, ~rad for
            small errors, from the agent's own block) the positions of the desired values
            (n, c), else None.
        """
        if self.agent_reward_weights["coordinate"] == 0.0:
            return np.zeros((self.n, 0), dtype=np.int64), np.ones(0), None
        if system.local_views == "own_blocks":
            measured, desired = env.own_bearing_columns()
            return measured, np.ones(measured.shape[1]), desired
        layout = env.observation_layout()
        names = [b.name + "_error" for b in env.observation_coordinates
                 if b.owner == "quadrotor"]
        index = np.array([np.concatenate([layout.indices(name, i) for name in names])
                          for i in range(self.n)], dtype=np.int64)
        scale = np.concatenate([np.full(layout.entry(name).size // self.n,
                                        layout.entry(name).scale) for name in names])
        return index, scale, None

    def _quad_positions(self, env: Any, system: SystemSpec) -> tuple[
            NDArray[np.int64], tuple[float, float]]:
        """Where the quadrotors' relative positions lie in the team observation.

        Returns:
            Their positions (n, 3) in the team observation, and (reach, r): the
            observation's scale of them (m) and the quadrotors' collision radius (m).
        """
        if self.agent_reward_weights["clearance"] == 0.0:
            return np.zeros((self.n, 0), dtype=np.int64), (1.0, 1.0)
        if system.local_views == "own_blocks":
            raise ValueError("agent_reward_weights['clearance'] needs a load system (the "
                             "quadrotors' positions in a named layout); this system has none")
        layout = env.observation_layout()
        index = np.array([layout.indices("quad_position", i) for i in range(self.n)])
        reach = 1.0 / layout.entry("quad_position").scale
        return index, (reach, float(env.config.quadrotor.radius))

    def clearances(self, team_obs: NDArray[np.float32]) -> NDArray[np.float64]:
        """Every agent's clearance clip((d_i - 2 r) / (2 r), 0, 1), (N, n).

        d_i is the distance (m) to its nearest neighbour, from the team observations (N, D).
        """
        reach, radius = self._clearance_scale
        p = team_obs[:, self._position_index].astype(float) * reach  # (N, n, 3), m
        d = np.linalg.norm(p[:, :, None, :] - p[:, None, :, :], axis=-1)
        d[:, np.arange(self.n), np.arange(self.n)] = np.inf
        return np.clip((d.min(axis=2) - 2.0 * radius) / (2.0 * radius), 0.0, 1.0)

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
        local = self.local(team_obs, None if self.channel is None else self.channel.held)
        if not self.agent_id:
            return local
        eye = np.broadcast_to(self._eye, (local.shape[0], self.n, self.n))
        return np.concatenate([local, eye], axis=2)

    def rewards(self, team: NDArray[np.float64], actions: NDArray[np.float64],
                crashed: NDArray[np.bool_],
                team_obs: NDArray[np.float32] | None = None) -> NDArray[np.float64]:
        """Per-agent rewards (N, n) after a step (dead agents 0; ``lives`` updated first).

        Args:
            team: Team rewards (N,).
            actions: The agents' normalised actions (N, n, width).
            crashed: Whether each team crashed (N,).
            team_obs: The team observations after the step (N, D); needed by the
                ``coordinate`` and ``clearance`` terms.
        """
        error, clearance = None, None
        if self._coordinate_index.shape[1] or self._position_index.shape[1]:
            if team_obs is None:
                raise ValueError("the coordinate and clearance reward terms need the team "
                                 "observations")
            if self._coordinate_index.shape[1]:
                error = (team_obs[:, self._coordinate_index].astype(float)
                         / self._coordinate_scale)
                if self._coordinate_desired is not None:
                    error -= team_obs[:, self._coordinate_desired]
            if self._position_index.shape[1]:
                clearance = self.clearances(team_obs)
        return agent_rewards(team, actions, crashed, self.reward_mix, self._effort_width,
                             self.lives.alive, self.agent_reward_weights, error,
                             self._angle_width, clearance)
