"""Train the multi-agent envs with RLlib PPO (``multilift train --backend rllib CONFIG``).

The team env is :func:`multilift.envs.parallel_env` behind RLlib's PettingZoo wrapper,
mended (:mod:`multilift.training.rllib_env`). RLlib runs on a local Ray instance by
default, or on the cluster at ``--ray ADDRESS``: its env runners sample on the workers,
the learner updates in this process. Config keys (``configs/train/acts_hover_rllib_*.yaml``):

- ``env_id``, ``env_kwargs``: as the stable-baselines3 path (every env argument);
- ``multi_agent``: ``system``, ``communication``, ``reward_mix`` (``agent_id`` and
  ``centralized_critic`` belong to the SB3 path and are refused here);
- ``policies``: ``shared`` (one policy for every quadrotor, parameter sharing) or
  ``independent`` (one policy per quadrotor, ``quad_0`` ...);
- ``algorithm`` (``PPO``), ``algorithm_kwargs`` (``PPOConfig.training``: ``lr``,
  ``gamma``, ``lambda_``, ``train_batch_size_per_learner``, ``minibatch_size``,
  ``num_epochs`` ...), ``model`` (``DefaultModelConfig``: ``fcnet_hiddens`` ...);
- ``num_env_runners``, ``num_envs_per_env_runner``: the sampling workers (one CPU each);
- ``total_timesteps`` (team env steps), ``seed``, ``checkpoint_every`` and
  ``eval_every`` (env steps), ``eval_seeds``, ``out_dir`` and ``policy_dir`` (the run
  folder, optional, and the committed one: as the SB3 path's, with ``--out``,
  ``--seed``, ``--total-timesteps`` and ``--into-policies``,
  :mod:`multilift.training.run_record`).

The run folder is that of the SB3 path: ``model/`` (the final RLlib checkpoint),
``run.json`` (written at the end: ``"backend": "rllib"``, env id and arguments, the
``multi_agent`` block, the policy of each agent, provenance: what ``multilift bench
--policy`` rebuilds the env and loads the policy from,
:mod:`multilift.evaluation.rllib_policy`), ``eval.csv`` (the learning curve on held-out
seeds) and ``checkpoints/latest/`` with ``state.json``
(written whole, then renamed), from which ``--resume`` continues.
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from pydantic import Field

from multilift.configs.strict_model import StrictModel
from multilift.envs.core.system_spec import spec_of_multiagent_name
from multilift.evaluation.ray_session import LOCAL, ray_session
from multilift.evaluation.results_io import atomic_write
from multilift.training import learning_curve
from multilift.training.multiagent import MultiAgentConfig
from multilift.training.run_record import (
    RunOptions,
    apply_options,
    check_run_folder,
    invocation,
    make_run_folder,
    write_record,
)

#: ``run.json``'s backend, and the final checkpoint's folder name in the run folder.
BACKEND, MODEL_DIR = "rllib", "model"


class RLlibTrainConfig(StrictModel):
    """An RLlib training run (see the module docstring)."""

    env_id: str = "multilift/ACTS-v1"
    env_kwargs: dict[str, Any] = Field(default_factory=dict)
    multi_agent: MultiAgentConfig
    policies: Literal["shared", "independent"] = "shared"
    algorithm: Literal["PPO"] = "PPO"
    algorithm_kwargs: dict[str, Any] = Field(default_factory=dict)
    model: dict[str, Any] = Field(default_factory=lambda: {"fcnet_hiddens": [128, 128]})
    num_env_runners: int = Field(1, ge=0, le=1024)
    num_envs_per_env_runner: int = Field(1, ge=1, le=1024)
    total_timesteps: int = Field(gt=0)
    seed: int = Field(0, ge=0)
    checkpoint_every: int = Field(100_000, gt=0)
    eval_every: int = Field(100_000, gt=0)
    eval_seeds: list[int] = Field(default_factory=lambda: list(range(1000, 1005)))
    out_dir: str | None = None
    policy_dir: str | None = None


class AgentPolicies:
    """RLlib's ``policy_mapping_fn``: the policy id of each agent (picklable)."""

    def __init__(self, policy_of: Mapping[str, str]) -> None:
        self.policy_of = dict(policy_of)

    def __call__(self, agent_id: str, episode: Any = None, **kwargs: Any) -> str:
        """The policy id of ``agent_id``."""
        return self.policy_of[agent_id]


def check_config(cfg: RLlibTrainConfig) -> None:
    """Refuse what RLlib runs do not offer, saying what to do instead.

    Raises:
        ValueError: naming the field.
    """
    ma = cfg.multi_agent
    gym_id = spec_of_multiagent_name(ma.system).gym_id
    if gym_id != cfg.env_id:
        raise ValueError(f"multi_agent.system {ma.system!r} flies {gym_id}, "
                         f"but env_id is {cfg.env_id!r}")
    if ma.agent_id or ma.centralized_critic:
        raise ValueError("multi_agent.agent_id and multi_agent.centralized_critic are options "
                         "of the stable-baselines3 path; with RLlib use policies: independent "
                         "for one policy per quadrotor")
    from multilift.envs.models.communication import check_communication

    try:
        check_communication(ma.communication)
    except TypeError as err:
        raise ValueError(str(err)) from None


def env_config(cfg: RLlibTrainConfig) -> dict[str, Any]:
    """The RLlib env config: the system and :func:`multilift.envs.parallel_env`'s kwargs."""
    ma = cfg.multi_agent
    return {"system": ma.system, "communication": ma.communication,
            "reward_mix": ma.reward_mix, **cfg.env_kwargs}


def agent_policies(cfg: RLlibTrainConfig) -> dict[str, str]:
    """The policy id of each agent; builds the env once, so bad env arguments fail here."""
    from multilift.training.rllib_env import make_team_env

    env = make_team_env(env_config(cfg))
    agents = [str(a) for a in env.possible_agents]
    env.close()
    return {a: ("shared" if cfg.policies == "shared" else a) for a in agents}


def build_algorithm(cfg: RLlibTrainConfig, policy_of: Mapping[str, str]) -> Any:
    """The RLlib PPO algorithm of a run (Ray must be initialised).

    Raises:
        ValueError: if RLlib rejects ``algorithm_kwargs`` or ``model``.
    """
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    from multilift.training.rllib_env import register_team_env

    name = register_team_env(cfg.multi_agent.system)
    try:
        config = (
            PPOConfig()
            .environment(name, env_config=env_config(cfg))
            .framework("torch")
            .env_runners(num_env_runners=cfg.num_env_runners,
                         num_envs_per_env_runner=cfg.num_envs_per_env_runner,
                         num_cpus_per_env_runner=1)
            .multi_agent(policies=set(policy_of.values()),
                         policy_mapping_fn=AgentPolicies(policy_of))
            .rl_module(model_config=DefaultModelConfig(**cfg.model))
            .training(**cfg.algorithm_kwargs)
            .debugging(seed=cfg.seed)
        )
        return config.build_algo()
    except TypeError as err:
        raise ValueError(f"algorithm_kwargs or model rejected by RLlib's PPO: {err}") from None


def save_checkpoint(algo: Any, path: Path) -> None:
    """Save the algorithm to the folder ``path`` whole: a new folder, then a rename."""
    tmp = path.with_name(path.name + ".partial")
    old = path.with_name(path.name + ".old")
    for stale in (tmp, old):
        shutil.rmtree(stale, ignore_errors=True)
    algo.save_to_path(str(tmp.resolve()))
    if path.exists():
        path.rename(old)
    tmp.rename(path)
    shutil.rmtree(old, ignore_errors=True)


def team_policy(algo: Any, policy_of: Mapping[str, str]) -> Any:
    """The algorithm's present modules behind the benchmark's ``predict``."""
    from multilift.evaluation.rllib_policy import RLlibTeamPolicy

    return RLlibTeamPolicy({pid: algo.get_module(pid) for pid in set(policy_of.values())},
                           policy_of)


def _sampled_steps(result: Mapping[str, Any]) -> int:
    """Env steps sampled in one training iteration."""
    from ray.rllib.utils.metrics import ENV_RUNNER_RESULTS, NUM_ENV_STEPS_SAMPLED

    return int(result[ENV_RUNNER_RESULTS][NUM_ENV_STEPS_SAMPLED])


def train_rllib(path: str | Path, resume: bool = False, address: str | None = None,
                progress: bool = True, options: RunOptions | None = None) -> Path:
    """Train (or resume) the RLlib run described by the YAML at ``path``.

    Args:
        path: The training config.
        resume: Continue from ``checkpoints/latest``.
        address: A Ray cluster address (``None``: a local instance).
        progress: Show a progress bar.
        options: The command line's run folder and overrides.

    Returns:
        The final checkpoint's folder (``out_dir/model``).

    Raises:
        ValueError: for an invalid config, options or env arguments, a run folder that
            holds a run (without ``resume``), or a missing checkpoint.
        RuntimeError: if Ray is missing or the cluster cannot be reached.
    """
    from tqdm import tqdm

    from multilift.evaluation.ray_session import import_ray
    from multilift.training.sb3 import load_train_config

    import_ray(rllib=True)
    options = options or RunOptions()
    cfg = apply_options(load_train_config(path, RLlibTrainConfig), options, path, resume)
    check_config(cfg)
    out = Path(cfg.out_dir)
    ckpt_dir, latest = out / "checkpoints", out / "checkpoints" / "latest"
    check_run_folder(out, resume, ckpt_dir / "state.json")
    if resume and not latest.is_dir():
        raise ValueError(f"--resume: no checkpoint at {latest}")
    policy_of = agent_policies(cfg)
    make_run_folder(out)
    import torch

    torch.set_num_threads(1)  # the learner's update is small; the env runners get the cores
    with ray_session(address or LOCAL):
        algo = build_algorithm(cfg, policy_of)
        try:
            state = {"timesteps": 0, "wall_time_s": 0.0}
            if resume:
                algo.restore_from_path(str(latest.resolve()))
                state = json.loads((ckpt_dir / "state.json").read_text())
            _train_loop(algo, cfg, policy_of, state, ckpt_dir, progress, tqdm)
            save_checkpoint(algo, out / MODEL_DIR)
            write_record(out, {**run_record(cfg, policy_of, state),
                               **invocation("completed", path, options)})
        finally:
            algo.stop()
    return out / MODEL_DIR


def _train_loop(algo: Any, cfg: RLlibTrainConfig, policy_of: Mapping[str, str],
                state: dict[str, Any], ckpt_dir: Path, progress: bool, tqdm: Any) -> None:
    """Iterate until ``total_timesteps``; evaluate and checkpoint on the way and at the end."""
    import gymnasium as gym

    from multilift.envs.multiagent.rows import TeamRowsWrapper

    options = cfg.multi_agent.model_dump()

    def make_env() -> Any:
        return TeamRowsWrapper(gym.make(cfg.env_id, **cfg.env_kwargs), options)

    def evaluate() -> None:
        row = learning_curve.evaluate(make_env, team_policy(algo, policy_of), cfg.eval_seeds,
                                      state["timesteps"], state["wall_time_s"])
        learning_curve.append_row(ckpt_dir.parent / "eval.csv", row)
        bar.write(learning_curve.describe(row, len(cfg.eval_seeds)))

    def checkpoint() -> None:
        save_checkpoint(algo, ckpt_dir / "latest")
        atomic_write(ckpt_dir / "state.json", json.dumps(state))

    last_eval = last_ckpt = state["timesteps"]
    bar = tqdm(total=cfg.total_timesteps, initial=state["timesteps"], unit="step",
               desc="train (rllib)", disable=not progress, dynamic_ncols=True)
    while state["timesteps"] < cfg.total_timesteps:
        start = time.perf_counter()
        result = algo.train()
        state["wall_time_s"] += time.perf_counter() - start
        steps = _sampled_steps(result)
        state["timesteps"] += steps
        bar.update(steps)
        ret = result.get("env_runners", {}).get("episode_return_mean")
        if ret is not None:
            bar.set_postfix(ep_return=f"{ret:.1f}")
        if state["timesteps"] >= cfg.total_timesteps:
            break
        if state["timesteps"] - last_eval >= cfg.eval_every:
            last_eval = state["timesteps"]
            evaluate()
        if state["timesteps"] - last_ckpt >= cfg.checkpoint_every:
            last_ckpt = state["timesteps"]
            checkpoint()
    evaluate()
    checkpoint()
    bar.close()


def run_record(cfg: RLlibTrainConfig, policy_of: Mapping[str, str],
               state: Mapping[str, Any]) -> dict[str, Any]:
    """What ``bench --policy`` needs to rebuild the env and load the policy; provenance."""
    from multilift.evaluation.provenance import git_revision, package_versions

    return {
        "schema": 1, "backend": BACKEND, "env_id": cfg.env_id, "env_kwargs": cfg.env_kwargs,
        "residual": None, "multi_agent": cfg.multi_agent.model_dump(),
        "policies": dict(policy_of), "algorithm": cfg.algorithm, "model": MODEL_DIR,
        "trained_timesteps": int(state["timesteps"]), "wall_time_s": state["wall_time_s"],
        "threads": "torch 1 thread for the learner; 1 thread per env runner",
        "config": cfg.model_dump(), "git": git_revision(),
        "versions": {**package_versions(), **_versions("ray", "torch", "pettingzoo")},
    }


def _versions(*names: str) -> dict[str, str]:
    from importlib import metadata

    return {name: metadata.version(name) for name in names}
