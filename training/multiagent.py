"""Multi-agent training (``multilift train --multi-agent CONFIG``): the config's block.

A training config with a ``multi_agent`` block trains one policy shared by every
quadrotor of a team (parameter sharing) with the single-agent machinery of
:mod:`multilift.training.sb3` (same run folder, ``run.json``, checkpoints, ``eval.csv``,
``--resume`` and ``multilift bench --policy``). The env is the batched multi-agent env
(:func:`multilift.envs.parallel_vec_env`) behind an SB3 VecEnv whose rows are the
(copy, agent) pairs (:class:`multilift.training.ma_vec_env.MultiAgentVecEnv`): each agent
acts on its own local observation and learns from its own reward.

The block (:class:`MultiAgentConfig`):

- ``system``: ``ACTS``, ``FlyCrane`` or ``BearingFormation`` (must be the system of
  ``env_id``);
- ``communication``: the neighbours' links (``neighbours``, ``delay_steps``,
  ``drop_rate``) or ``null``; ``reward_mix``: the local/shared reward mix beta, and
  ``agent_reward_weights`` the weights of the agent's own terms
  (:mod:`~multilift.envs.multiagent.rewards`: ``effort``, ``coordinate``, ``clearance``);
- ``agent_id``: append a one-hot of the agent's index to its row. This is how the
  shared policy specialises per agent (independent policies): one network, but it can
  act differently for each quadrotor. One PPO per agent over agent-sliced envs is not
  offered, because SB3's ``learn`` owns the env loop: n learners cannot step one team
  together without a rollout loop of our own;
- ``centralized_critic``: append the team's global state to every row; PPO's critic
  sees it, the actor does not (:class:`~multilift.training.ma_vec_env.CentralCriticPolicy`,
  PPO only). Evaluation and deployment feed the same rows; the actor's columns of the
  state are masked to zero, so its action depends on the local observation only.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

from pydantic import Field

from multilift.configs.strict_model import StrictModel
from multilift.envs.core.system_spec import spec_of_multiagent_name


class MultiAgentConfig(StrictModel):
    """The ``multi_agent`` block of a training config (see the module docstring)."""

    system: Literal["ACTS", "FlyCrane", "BearingFormation"]
    communication: dict[str, Any] | None = None
    reward_mix: float = Field(0.0, ge=0, le=1)
    agent_reward_weights: dict[str, float] | None = None
    agent_id: bool = False
    centralized_critic: bool = False


def check_multi_agent(cfg: Any, flag: bool) -> None:
    """Refuse configs that do not fit ``--multi-agent`` (or that need it).

    Args:
        cfg: A :class:`~multilift.training.sb3.TrainConfig`.
        flag: Whether ``--multi-agent`` was given.

    Raises:
        ValueError: saying what does not fit.
    """
    ma = cfg.multi_agent
    if flag and ma is None:
        raise ValueError("--multi-agent: the config has no multi_agent block (system, "
                         "communication, reward_mix, agent_id, centralized_critic)")
    if ma is None:
        return
    if not flag:
        raise ValueError("the config has a multi_agent block: train it with "
                         "`multilift train --multi-agent CONFIG`")
    gym_id = spec_of_multiagent_name(ma.system).gym_id
    if gym_id != cfg.env_id:
        raise ValueError(f"multi_agent.system {ma.system!r} flies {gym_id}, "
                         f"but env_id is {cfg.env_id!r}")
    if cfg.residual is not None:
        raise ValueError("multi_agent runs have no residual (each agent flies its own share)")
    if cfg.vec_env != "batched":
        raise ValueError("multi_agent runs use the batched env (vec_env: batched)")
    if ma.centralized_critic and cfg.algorithm != "PPO":
        raise ValueError("multi_agent.centralized_critic needs algorithm PPO")
    from multilift.envs.models.communication import check_communication
    from multilift.envs.multiagent.rewards import check_agent_reward_weights

    try:
        check_communication(ma.communication)
    except TypeError as err:
        raise ValueError(str(err)) from None
    check_agent_reward_weights(ma.agent_reward_weights)


def policy_and_kwargs(cfg: Any, vec: Any, kwargs: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
    """The SB3 policy (name or class) and algorithm kwargs of a multi-agent run."""
    if not cfg.multi_agent.centralized_critic:
        return cfg.policy, kwargs
    if cfg.policy != "MlpPolicy":
        raise ValueError("multi_agent.centralized_critic builds its own MLP policy; leave "
                         "policy as MlpPolicy")
    from multilift.training.ma_vec_env import CentralCriticPolicy

    policy_kwargs = {**kwargs.get("policy_kwargs", {}),
                     "actor_columns": vec.layout.actor_columns}
    return CentralCriticPolicy, {**kwargs, "policy_kwargs": policy_kwargs}


def team_evaluation(cfg: Any, model: Any) -> tuple[Callable[[], Any], Any]:
    """Evaluation of a shared policy: a maker of its envs, and the policy flying them.

    Each env is a single env with one row per agent (``TeamRowsWrapper``).
    """
    import gymnasium as gym

    from multilift.envs.multiagent.rows import SharedTeamPolicy, TeamRowsWrapper

    options = cfg.multi_agent.model_dump()

    def make_env() -> Any:
        return TeamRowsWrapper(gym.make(cfg.env_id, **cfg.env_kwargs), options)

    return make_env, SharedTeamPolicy(model)
