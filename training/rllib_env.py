"""multilift's PettingZoo envs for RLlib (new API stack ``MultiAgentEnv``).

RLlib's own ``ParallelPettingZooEnv`` (ray 2.60) needs two mends for a PettingZoo 1.28
env: its constructor resets the env (to read ``agents``, which are empty before a
reset; PettingZoo gives ``possible_agents`` for that), spending a reset that is not
seeded; and its ``render`` calls ``render(self.render_mode)`` where PettingZoo's
``render()`` takes no argument. :class:`TeamMultiAgentEnv` is that wrapper with both
mended. :func:`register_team_env` registers it with Tune under one name per system, so
env runners on any node build it from the config alone.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
from ray.rllib.env.multi_agent_env import MultiAgentEnv
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv


class TeamMultiAgentEnv(ParallelPettingZooEnv):
    """RLlib's PettingZoo wrapper over :func:`multilift.envs.parallel_env`, mended.

    Args:
        par_env: A PettingZoo ``ParallelEnv`` (``possible_agents`` set at construction).
    """

    def __init__(self, par_env: Any) -> None:
        MultiAgentEnv.__init__(self)  # not ParallelPettingZooEnv's: it resets the env
        self.par_env = par_env
        self.render_mode = getattr(par_env, "render_mode", None)
        self.possible_agents = list(par_env.possible_agents)
        self.agents = list(self.possible_agents)
        self._agent_ids = set(self.possible_agents)
        self.observation_space = gym.spaces.Dict(
            {a: par_env.observation_space(a) for a in self.possible_agents})
        self.action_space = gym.spaces.Dict(
            {a: par_env.action_space(a) for a in self.possible_agents})

    def render(self) -> Any:
        """PettingZoo's ``render()``, which takes no argument."""
        return self.par_env.render()


def make_team_env(config: dict[str, Any]) -> TeamMultiAgentEnv:
    """Build the RLlib env from an env config: ``system`` plus ``parallel_env``'s kwargs."""
    from multilift.envs import parallel_env

    kwargs = dict(config)
    system = kwargs.pop("system")
    return TeamMultiAgentEnv(parallel_env(system, **kwargs))


def register_team_env(system: str) -> str:
    """Register the multilift env of ``system`` with Tune; return its name."""
    from ray.tune.registry import register_env

    name = f"multilift_{system}_team"
    register_env(name, make_team_env)
    return name
