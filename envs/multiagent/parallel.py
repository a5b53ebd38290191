"""PettingZoo ``ParallelEnv`` of a quadrotor team: one agent per quadrotor.

Built on the single-agent env object itself (same keyword arguments, simulation, step
kernel, task, reward and termination): a step concatenates the agents' actions into the
team's joint action and calls that env's ``step``, so the two cannot drift apart.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from pettingzoo import ParallelEnv

from multilift.envs.core.system_spec import SystemSpec
from multilift.envs.gl_backend import available_render_modes
from multilift.envs.multiagent.team import TeamAdapter


def numeric_info(info: dict[str, Any]) -> dict[str, Any]:
    """An agent's ``info``: the team's, less the termination's name (its code stays)."""
    return {key: value for key, value in info.items() if key != "termination"}


class CableTeamParallelEnv(ParallelEnv):
    """n quadrotors (agents ``quad_0`` ... ``quad_{n-1}``) carrying one load.

    ## Action Space
    Per agent ``Box(-1, 1, (3,))`` (``(4,)`` at ``rotor``): its own share of the single
    env's normalised action at the configured ``action_level``; the joint action is the
    agents' actions concatenated in agent order.

    ## Observation Space
    Per agent, its local observation (see
    :mod:`multilift.envs.multiagent.observations`): the load's tracking error terms, its
    own cable coordinates' terms, its own state and the load's velocity relative to it,
    scaled as the single env's observation, with its finite bounds; with
    ``communication`` the other agents' states as received, delayed by ``delay_steps``
    control periods and lost with probability ``drop_rate`` (the last value received is
    held). ``state()`` is the single env's (global) observation, for centralized critics.

    With ``agent_id`` its one-hot agent index (n entries in [0, 1]) is appended (off by
    default).

    ## Rewards
    Live agents get the team's reward; with ``reward_mix`` = beta > 0 each agent's is
    ``(1 - beta) r_team + beta k_i`` with k_i its own terms mixed by
    ``agent_reward_weights``: ``effort`` (``exp(-|a_i|^2 / w_a)``, the default alone) and
    ``coordinate`` (``exp(-(|e_i| / w_C)^2)``, its own cable or leg coordinates' error),
    0 on a crash (:mod:`~multilift.envs.multiagent.rewards`). An agent earns 0 in the step
    its quadrotor is lost.

    ## Episode End
    An agent whose quadrotor is lost (a scenario's motor fault to zero thrust) terminates
    alone (:mod:`~multilift.envs.multiagent.lives`): ``terminations[agent]`` is true, it
    leaves ``agents``, and the team goes on (the physics continues with the dead
    quadrotor on its cable; its action, if still given, is ignored: the trim is flown).
    Otherwise all agents terminate (a team crash) or truncate (the task's duration, or
    ``max_cycles``) together, and ``agents`` becomes empty.

    ## Info
    ``infos[agent]`` is the team's ``info`` with numbers and fixed-shape numeric arrays
    only, so that TorchRL, BenchMARL and RLlib can batch it: why the episode ended is
    ``info["termination_code"]`` (:data:`~multilift.envs.core.termination.TERMINATION_CODES`;
    the single env's ``info["termination"]`` name is left out), the crash contacts are
    flags (``contact_*``); ``info["agent_termination_code"]`` says why that agent ended
    (``agent:motor_lost``, or the team's code when the team's episode ended; 0 while it
    goes on).

    Args:
        env_cls: The single-agent env class.
        system: The system's coordinate split.
        communication: ``{"neighbours": True, "delay_steps": k, "drop_rate": p}`` or None.
        reward_mix: beta in [0, 1].
        agent_reward_weights: ``{"effort": w_e, "coordinate": w_c}`` (>= 0, sum 1).
        agent_id: Append the one-hot agent index to each local observation.
        render_mode: ``rgb_array``, or ``human`` where there is a display (as the single
            env); ``metadata["render_modes"]`` lists the modes this process can honour.
        **env_kwargs: Keyword arguments of the single env.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 30,
                "is_parallelizable": True}

    def __init__(self, env_cls: type, system: SystemSpec, communication: Any = None,
                 reward_mix: float = 0.0, agent_reward_weights: Any = None,
                 agent_id: bool = False, render_mode: str | None = None,
                 **env_kwargs: Any) -> None:
        self.env = env_cls(render_mode=render_mode, **env_kwargs)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "name": f"multilift_{self.env.system}_v0",
                         "render_modes": available_render_modes()}
        self.team = TeamAdapter([self.env], system, communication, reward_mix,
                                agent_reward_weights, agent_id)
        n = self.env.action_map.n
        self.possible_agents = [f"quad_{i}" for i in range(n)]
        self.agents: list[str] = []
        self._observation_spaces = {a: self.team.agent_observation_space
                                    for a in self.possible_agents}
        self._action_spaces = {a: gym.spaces.Box(-1.0, 1.0, (self.team.width,), np.float32)
                               for a in self.possible_agents}
        self.state_space = self.env.observation_space
        self._rows = np.zeros(1, dtype=np.int64)
        self._team_obs = np.zeros((1,) + self.env.observation_space.shape, dtype=np.float32)

    def observation_space(self, agent: str) -> gym.spaces.Box:
        """The agent's observation space (the same object on every call)."""
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> gym.spaces.Box:
        """The agent's action space (the same object on every call)."""
        return self._action_spaces[agent]

    def _dicts(self, local: np.ndarray) -> dict[str, np.ndarray]:
        return {a: local[0, i] for i, a in enumerate(self.possible_agents)}

    def reset(self, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
        """Reset the team; every agent is alive again."""
        obs, info = self.env.reset(seed=seed, options=options)
        self._team_obs[0] = obs
        self.agents = list(self.possible_agents)
        self.team.lives.reset()
        local = self.team.observe(self._team_obs, np.zeros(0, dtype=np.int64), None)
        return self._dicts(local), {a: {**numeric_info(info), "agent_termination_code": 0}
                                    for a in self.agents}

    def joint_action(self, actions: dict[str, Any]) -> np.ndarray:
        """The single env's action: the agents' actions concatenated in agent order.

        A dead agent's action (given or not) is ignored: its part is the trim (zero).

        Raises:
            ValueError: for a missing live agent, an unknown agent or a wrong action shape.
        """
        unknown = set(actions) - set(self.possible_agents)
        if unknown:
            raise ValueError(f"actions for unknown agents {sorted(unknown)}; agents are "
                             f"{self.possible_agents}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions missing for {missing}: every live quadrotor needs one "
                             "each step")
        width = self.team.width
        parts = []
        for i, a in enumerate(self.possible_agents):
            if not self.team.lives.alive[0, i]:
                parts.append(np.zeros(width))
                continue
            act = np.asarray(actions[a], dtype=float)
            if act.shape != (width,):
                raise ValueError(f"action of {a} has shape {act.shape}, must be ({width},) at "
                                 f"action_level={self.env.action_level!r}")
            parts.append(act)
        return np.concatenate(parts)

    def step(self, actions: dict[str, Any]) -> tuple[dict[str, Any], dict[str, float],
                                                     dict[str, bool], dict[str, bool],
                                                     dict[str, Any]]:
        """Step the team one control period with every agent's action."""
        if not self.agents:
            raise RuntimeError("step() after the episode ended; call reset() first")
        joint = self.joint_action(actions)
        self.team.draw_drops(self._rows)
        obs, reward, terminated, truncated, info = self.env.step(joint)
        self._team_obs[0] = obs
        local = self.team.observe(self._team_obs, self._rows, np.zeros(0, dtype=np.int64))
        died = self.team.lives.update(self._rows)[0]
        rewards = self.team.rewards(np.array([reward]), joint.reshape(1, self.team.n, -1),
                                    np.array([terminated]), self._team_obs)[0]
        codes = self.team.lives.codes[0]
        base = numeric_info(info)
        stepped = [(i, a) for i, a in enumerate(self.possible_agents) if a in self.agents]
        infos = {}
        for i, a in stepped:
            own = int(codes[i]) if died[i] else (
                base["termination_code"] if terminated or truncated else 0)
            infos[a] = {**base, "agent_termination_code": own}
        out = ({a: local[0, i] for i, a in stepped},
               {a: float(rewards[i]) for i, a in stepped},
               {a: bool(terminated or died[i]) for i, a in stepped},
               {a: bool(truncated and not died[i]) for i, a in stepped}, infos)
        self.agents = ([] if terminated or truncated else
                       [a for i, a in stepped if not died[i]])
        return out

    def state(self) -> np.ndarray:
        """The global state: the single env's observation (float32)."""
        return self._team_obs[0].copy()

    def render(self) -> np.ndarray | None:
        """Render as the single env does (``rgb_array`` frame, or the viewer)."""
        return self.env.render()

    def close(self) -> None:
        """Release the renderer and viewer."""
        self.env.close()
