"""Train a stable-baselines3 policy on a multilift env from a YAML config.

``multilift train CONFIG [--resume]``. Config keys (``configs/train/*.yaml`` are examples):

- ``env_id`` (``multilift/ACTS-v0``) and ``env_kwargs`` (every env argument: scenario,
  action level, fidelity, reward weights and widths, action scale, integral observation);
  domain randomisation is declared in the scenario (``disturbance.random``,
  ``task.initial_noise``) and drawn from each copy's own seeded generator;
- ``residual``: fly a baseline plus the policy (``controller``, ``scale``,
  ``policy_repeat``, ``gains``; :mod:`multilift.evaluation.residual`), or ``null``;
- ``algorithm`` (``PPO``, ``SAC`` or ``TD3``), ``policy`` (``MlpPolicy``) and
  ``algorithm_kwargs`` (passed through: ``policy_kwargs``, ``learning_rate``, ``verbose``...);
- ``total_timesteps``, ``n_envs`` (copy i is seeded ``seed + i``), ``seed``, ``vec_env``
  (``batched``: the compiled batch; ``dummy``: SB3's own);
- ``checkpoint_every`` and ``eval_every`` (env steps), ``eval_seeds`` (held-out seeds of
  the periodic evaluation, with the benchmark's metrics);
- ``out_dir``: the run folder;
- ``multi_agent``: a policy shared by the agents of a team (``multilift train --multi-agent``;
  :mod:`multilift.training.multiagent`), or ``null``.

The run folder holds ``model.zip`` (the final policy), ``run.json`` (the record that
``multilift bench --policy`` rebuilds the env from: env id, every env argument, the
residual settings, the resolved config, the thread plan, git revision and package
versions), ``eval.csv`` (the learning curve), ``checkpoints/`` (written atomically, with
the replay buffer for off-policy algorithms) and ``tb/`` (TensorBoard, when installed).
"""

from __future__ import annotations

import csv
import json
import os
import time
import zipfile
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import Field, ValidationError

from multilift.configs.files import validation_error_to_value_error
from multilift.configs.schema import StrictModel
from multilift.evaluation.results_io import atomic_write
from multilift.training.multiagent import MultiAgentConfig, check_multi_agent
from multilift.training.threads import ThreadPlan, apply_thread_plan, plan_threads

ALGORITHMS = ("PPO", "SAC", "TD3")
RUN_RECORD = "run.json"


class ResidualConfig(StrictModel):
    """A residual policy over a baseline (see :mod:`multilift.evaluation.residual`)."""

    controller: str
    scale: float = Field(0.1, ge=0, le=2)
    policy_repeat: int = Field(1, ge=1, le=1000)
    gains: dict[str, Any] | None = None


class TrainConfig(StrictModel):
    """A training run (see the module docstring)."""

    env_id: str = "multilift/ACTS-v0"
    env_kwargs: dict[str, Any] = Field(default_factory=dict)
    residual: ResidualConfig | None = None
    algorithm: Literal["PPO", "SAC", "TD3"] = "PPO"
    policy: str = "MlpPolicy"
    algorithm_kwargs: dict[str, Any] = Field(default_factory=dict)
    total_timesteps: int = Field(gt=0)
    n_envs: int = Field(16, ge=1, le=4096)
    vec_env: Literal["batched", "dummy"] = "batched"
    seed: int = Field(0, ge=0)
    checkpoint_every: int = Field(200_000, gt=0)
    eval_every: int = Field(200_000, gt=0)
    eval_seeds: list[int] = Field(default_factory=lambda: list(range(1000, 1005)))
    out_dir: str
    multi_agent: MultiAgentConfig | None = None


def load_train_config(path: str | Path, schema: type[StrictModel] = TrainConfig) -> Any:
    """Read and validate a training config (against ``schema``: SB3's, or RLlib's).

    Raises:
        ValueError: for a missing, empty or unparsable file, or invalid fields (named).
    """
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"training config {str(path)!r} not found")
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err)
        raise ValueError(f"training config {str(path)!r} is not valid YAML{where}: "
                         f"{problem}") from None
    if data is None:
        raise ValueError(f"training config {str(path)!r} is empty; it needs at least "
                         "total_timesteps and out_dir")
    if not isinstance(data, dict):
        raise ValueError(f"training config {str(path)!r} must be a mapping of keys")
    try:
        return schema.model_validate(data)
    except ValidationError as err:
        raise validation_error_to_value_error(err, f"training config {path}") from None


def _atomic_save(model: Any, path: Path) -> None:
    """Save an SB3 model to ``path`` through a temporary file and a rename."""
    tmp = path.with_name(path.stem + ".partial.zip")
    model.save(tmp)
    os.replace(tmp, path)


def load_checkpoint(algo: Any, path: Path, env: Any) -> Any:
    """Load an SB3 model; a truncated or foreign file is a ``ValueError`` naming it."""
    try:
        with zipfile.ZipFile(path) as zf:
            bad = zf.testzip()
        if bad is not None:
            raise zipfile.BadZipFile(f"corrupt member {bad}")
        return algo.load(path, env=env, device="cpu")
    except (zipfile.BadZipFile, EOFError, KeyError, RuntimeError, OSError, AssertionError,
            ValueError) as err:
        raise ValueError(f"checkpoint {path} is unreadable ({err}); delete it to resume "
                         "from the one before") from None


def make_train_env(cfg: TrainConfig) -> Any:
    """The SB3 VecEnv of a run, with episode statistics (VecMonitor)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    residual = cfg.residual.model_dump() if cfg.residual else None
    if cfg.multi_agent is not None:
        from multilift.training.ma_vec_env import make_multiagent_vec_env

        return VecMonitor(make_multiagent_vec_env(cfg))
    if cfg.vec_env == "batched":
        from multilift.training.vec_env import BatchedVecEnv

        vec: Any = BatchedVecEnv(cfg.env_id, cfg.n_envs, seed=cfg.seed, residual=residual,
                                 **cfg.env_kwargs)
    else:
        import gymnasium as gym

        from multilift.evaluation.residual import residual_env

        def make() -> Any:
            env = gym.make(cfg.env_id, **cfg.env_kwargs)
            return residual_env(env, **residual) if residual else env

        vec = DummyVecEnv([make] * cfg.n_envs)
        vec.seed(cfg.seed)
    return VecMonitor(vec)


def run_record(cfg: TrainConfig, plan: ThreadPlan, steps: int, wall_s: float) -> dict[str, Any]:
    """What ``bench --policy`` needs to rebuild the env, and the run's provenance."""
    from multilift.envs.core.observation_layout import env_layout_record
    from multilift.evaluation.provenance import git_revision, package_versions

    return {
        "schema": 1, "env_id": cfg.env_id, "env_kwargs": cfg.env_kwargs,
        "observation_layout": env_layout_record(cfg.env_id, cfg.env_kwargs),
        "residual": cfg.residual.model_dump() if cfg.residual else None,
        "multi_agent": cfg.multi_agent.model_dump() if cfg.multi_agent else None,
        "algorithm": cfg.algorithm, "model": "model.zip", "trained_timesteps": steps,
        "wall_time_s": wall_s, "threads": plan.describe(), "config": cfg.model_dump(),
        "git": git_revision(), "versions": package_versions(),
    }


def train_from_config(path: str | Path, resume: bool = False, progress: bool = True,
                      multi_agent: bool = False) -> Path:
    """Train (or resume) the run described by the YAML at ``path``; return the model path.

    ``multi_agent`` (``--multi-agent``) trains the config's ``multi_agent`` block.

    Raises:
        ValueError: for an invalid config, env arguments, or an unreadable checkpoint.
    """
    cfg = load_train_config(path)
    check_multi_agent(cfg, multi_agent)
    plan = plan_threads(cfg.n_envs)
    apply_thread_plan(plan)
    if progress:
        print(f"multilift train: {plan.describe()}")
    import stable_baselines3 as sb3

    from multilift.training.callbacks import TrainingMonitor

    out = Path(cfg.out_dir)
    ckpt_dir = out / "checkpoints"
    try:
        ckpt_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"out_dir {cfg.out_dir!r} cannot be created: {err}") from None
    vec = make_train_env(cfg)
    algo = getattr(sb3, cfg.algorithm)
    latest = ckpt_dir / "latest.zip"
    try:
        tb = str(out / "tb") if _has_tensorboard() else None
        if resume:
            if not latest.exists():
                raise ValueError(f"--resume: no checkpoint at {latest}")
            model = load_checkpoint(algo, latest, vec)
            buffer = ckpt_dir / "replay_buffer.pkl"
            if buffer.exists() and hasattr(model, "load_replay_buffer"):
                model.load_replay_buffer(buffer)
            model.tensorboard_log = tb
        else:
            kwargs = {"verbose": 0, "device": "cpu", "seed": cfg.seed, "tensorboard_log": tb,
                      **cfg.algorithm_kwargs}
            policy: Any = cfg.policy
            if cfg.multi_agent is not None:
                from multilift.training.multiagent import policy_and_kwargs

                policy, kwargs = policy_and_kwargs(cfg, vec.venv, kwargs)
            try:
                model = algo(policy, vec, **kwargs)
            except TypeError as err:
                raise ValueError(f"algorithm_kwargs rejected by {cfg.algorithm}: {err}") from None
        remaining = cfg.total_timesteps - model.num_timesteps
        monitor = TrainingMonitor(cfg, ckpt_dir, save=_atomic_save, progress=progress,
                                  total=cfg.total_timesteps)
        start = time.perf_counter()
        if remaining > 0:
            model.learn(total_timesteps=remaining, callback=monitor,
                        reset_num_timesteps=not resume, tb_log_name="run")
        wall = time.perf_counter() - start + monitor.previous_wall_s
        model_path = out / "model.zip"
        _atomic_save(model, model_path)
        atomic_write(out / RUN_RECORD, json.dumps(
            run_record(cfg, plan, int(model.num_timesteps), wall), indent=2))
    finally:
        vec.close()
    return model_path


def read_learning_curve(run_dir: str | Path) -> list[dict[str, float]]:
    """The rows of a run's ``eval.csv`` (steps, wall time and evaluation metrics)."""
    with open(Path(run_dir) / "eval.csv", newline="") as fh:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def _has_tensorboard() -> bool:
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return False
    return True
