"""Train a stable-baselines3 policy on a multilift env from a YAML config.

Config keys (``configs/train_acts_hover.yaml`` is an example):

- ``env_id`` (``multilift/ACTS-v0``) and ``env_kwargs`` (env arguments);
- ``algorithm`` (``PPO``, ``SAC`` or ``TD3``), ``algorithm_kwargs``;
- ``total_timesteps``, ``n_envs`` (copies get seeds ``seed + index``), ``seed``;
- ``vec_env``: ``batched`` (default: all copies stepped by the compiled batch,
  :class:`~multilift.training.vec_env.BatchedVecEnv`), ``dummy`` or ``subproc``
  (stable-baselines3's own);
- ``out_dir``: where ``model.zip``, the resolved config, package versions and the git
  revision are saved.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import yaml
from pydantic import Field, ValidationError

from multilift.configs.schema import StrictModel, validation_error_to_value_error

ALGORITHMS = ("PPO", "SAC", "TD3")


class TrainConfig(StrictModel):
    """A training run (see the module docstring)."""

    env_id: str = "multilift/ACTS-v0"
    env_kwargs: dict[str, Any] = Field(default_factory=dict)
    algorithm: str = "PPO"
    algorithm_kwargs: dict[str, Any] = Field(default_factory=dict)
    total_timesteps: int = Field(100_000, gt=0)
    n_envs: int = Field(1, ge=1, le=256)
    vec_env: Literal["batched", "dummy", "subproc"] = "batched"
    seed: int = 0
    out_dir: str = "runs/acts-hover-ppo"


def load_train_config(path: str | Path) -> TrainConfig:
    """Read and validate a training config."""
    data = yaml.safe_load(Path(path).read_text(encoding="utf-8")) or {}
    try:
        cfg = TrainConfig.model_validate(data)
    except ValidationError as err:
        raise validation_error_to_value_error(err, "training config") from None
    if cfg.algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm={cfg.algorithm!r} must be one of {ALGORITHMS}")
    return cfg


def train_from_config(path: str | Path, resume: bool = False) -> Path:
    """Train (or resume) the run described by the YAML at ``path``; return the model path."""
    import stable_baselines3 as sb3
    from stable_baselines3.common.env_util import make_vec_env

    from multilift.evaluation.provenance import git_revision, package_versions

    cfg = load_train_config(path)
    out = Path(cfg.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if cfg.vec_env == "batched":
        from multilift.training.vec_env import BatchedVecEnv

        vec = BatchedVecEnv(cfg.env_id, cfg.n_envs, seed=cfg.seed, **cfg.env_kwargs)
    else:
        from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

        vec = make_vec_env(
            lambda: gym.make(cfg.env_id, **cfg.env_kwargs), n_envs=cfg.n_envs, seed=cfg.seed,
            vec_env_cls=DummyVecEnv if cfg.vec_env == "dummy" else SubprocVecEnv,
        )
    algo = getattr(sb3, cfg.algorithm)
    model_path = out / "model.zip"
    if resume:
        if not model_path.exists():
            raise ValueError(f"--resume: no model at {model_path}")
        model = algo.load(model_path, env=vec, device="cpu")
    else:
        model = algo("MlpPolicy", vec, seed=cfg.seed, device="cpu", verbose=0,
                     **cfg.algorithm_kwargs)
    model.learn(total_timesteps=cfg.total_timesteps, progress_bar=False,
                reset_num_timesteps=not resume)
    model.save(model_path)
    (out / "config.json").write_text(json.dumps(cfg.model_dump(), indent=2))
    (out / "versions.json").write_text(json.dumps({"versions": package_versions(),
                                                   "git": git_revision()}, indent=2))
    vec.close()
    return model_path
