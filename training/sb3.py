"""Train a stable-baselines3 policy on a multilift env from a YAML config.

``multilift train CONFIG [--out DIR] [--seed N] [--total-timesteps N] [--resume]``; the
options override the config and are recorded in ``run.json``. Config keys
(``configs/train/*.yaml`` are examples):

- ``env_id`` (``multilift/ACTS-v1``) and ``env_kwargs`` (every env argument: scenario,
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
- ``out_dir``: the run folder (optional: ``--out``, else a fresh
  ``runs/<config stem>-<time>/``), and ``policy_dir``: the committed run folder under
  ``training/policies/`` a shipped config reproduces, written only with
  ``--into-policies`` (for the project's maintainers); see
  :mod:`multilift.training.run_record`;
- ``multi_agent``: a policy shared by the agents of a team (``multilift train --multi-agent``;
  :mod:`multilift.training.multiagent`), or ``null``.

The run folder holds ``run.json`` (the record that ``multilift bench --policy`` rebuilds
the env from, written at the start and completed at the end; its keys:
:mod:`multilift.training.run_record`), ``checkpoints/`` (each benchable, written
atomically, with the replay buffer for off-policy algorithms), ``eval.csv`` (the learning
curve), ``model.zip`` (the final policy) and ``tb/`` (TensorBoard, when installed).
Ctrl-C keeps the present model as a checkpoint and raises
:class:`~multilift.training.run_record.TrainingInterrupted`.
"""

from __future__ import annotations

import csv
import difflib
import os
import time
import zipfile
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import Field, ValidationError

from multilift.configs.files import validation_error_to_value_error
from multilift.configs.strict_model import StrictModel
from multilift.evaluation.run_files import FINAL_MODEL
from multilift.training import learning_curve
from multilift.training.multiagent import MultiAgentConfig, check_multi_agent
from multilift.training.run_record import (
    RunOptions,
    TrainingInterrupted,
    apply_options,
    check_run_folder,
    invocation,
    make_run_folder,
    sb3_record,
    write_record,
)
from multilift.training.threads import apply_thread_plan, plan_threads

ALGORITHMS = ("PPO", "SAC", "TD3")


class ResidualConfig(StrictModel):
    """A residual policy over a baseline (see :mod:`multilift.evaluation.residual`)."""

    controller: str
    scale: float = Field(0.1, ge=0, le=2)
    policy_repeat: int = Field(1, ge=1, le=1000)
    gains: dict[str, Any] | None = None


class TrainConfig(StrictModel):
    """A training run (see the module docstring)."""

    env_id: str = "multilift/ACTS-v1"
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
    out_dir: str | None = None
    policy_dir: str | None = None
    multi_agent: MultiAgentConfig | None = None


def load_train_config(path: str | Path, schema: type[StrictModel] = TrainConfig) -> Any:
    """Read and validate a training config (against ``schema``: SB3's, or RLlib's).

    Raises:
        ValueError: for a missing, empty or unparsable file, or invalid fields (named).
    """
    p = Path(path)
    if not p.is_file():
        near = difflib.get_close_matches(p.name, [f.name for f in p.parent.glob("*.yaml")]
                                         if p.parent.is_dir() else [], n=3)
        hint = f"; did you mean {', '.join(str(p.parent / n) for n in near)}?" if near else ""
        raise ValueError(f"training config {str(path)!r} not found{hint}")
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
                         "total_timesteps")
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


def train_from_config(path: str | Path, resume: bool = False, progress: bool = True,
                      multi_agent: bool = False, options: RunOptions | None = None) -> Path:
    """Train (or resume) the run described by the YAML at ``path``; return the model path.

    Args:
        path: The training config.
        resume: Continue the run in the run folder from its last checkpoint (a stale
            ``model.zip`` is removed: its weights are those of the last checkpoint, and
            the learning curve's rows after that checkpoint are dropped).
        progress: Show a progress bar and the run folder.
        multi_agent: Train the config's ``multi_agent`` block (``--multi-agent``).
        options: The command line's run folder and overrides (``--out``, ``--seed``,
            ``--total-timesteps``, ``--into-policies``).

    Raises:
        ValueError: for an invalid config, options or env arguments, a run folder that
            already holds a run (without ``resume``), or an unreadable checkpoint.
        TrainingInterrupted: on Ctrl-C, once the present model is kept as a checkpoint.
    """
    options = options or RunOptions()
    cfg = apply_options(load_train_config(path), options, path, resume)
    check_multi_agent(cfg, multi_agent)
    out = Path(cfg.out_dir)
    latest = out / "checkpoints" / "latest.zip"
    check_run_folder(out, resume, latest)
    plan = plan_threads(cfg.n_envs)
    apply_thread_plan(plan)
    if progress:
        print(f"multilift train: run folder {out}; {plan.describe()}")
    import stable_baselines3 as sb3

    from multilift.training.callbacks import TrainingMonitor

    vec = make_train_env(cfg)
    algo = getattr(sb3, cfg.algorithm)
    try:
        model = _build_model(cfg, algo, vec, out, resume)
        ckpt_dir = make_run_folder(out)
        if resume:
            (out / FINAL_MODEL).unlink(missing_ok=True)
            learning_curve.drop_rows_after(out / "eval.csv", int(model.num_timesteps))
        monitor = TrainingMonitor(cfg, ckpt_dir, save=_atomic_save, progress=progress,
                                  total=cfg.total_timesteps)
        write_record(out, sb3_record(cfg, plan, int(model.num_timesteps),
                                     monitor.previous_wall_s,
                                     invocation("in_progress", path, options)))
        remaining = cfg.total_timesteps - model.num_timesteps
        start = time.perf_counter()
        if remaining > 0:
            try:
                model.learn(total_timesteps=remaining, callback=monitor,
                            reset_num_timesteps=not resume, tb_log_name="run")
            except KeyboardInterrupt:
                kept = monitor.keep_on_interrupt()
                raise TrainingInterrupted(out, kept, int(model.num_timesteps)) from None
        wall = time.perf_counter() - start + monitor.previous_wall_s
        model_path = out / FINAL_MODEL
        _atomic_save(model, model_path)
        write_record(out, sb3_record(cfg, plan, int(model.num_timesteps), wall,
                                     invocation("completed", path, options)))
    finally:
        vec.close()
    return model_path


def _build_model(cfg: TrainConfig, algo: Any, vec: Any, out: Path, resume: bool) -> Any:
    """A new model of the config, or the one of the run's last checkpoint (``resume``)."""
    ckpt_dir = out / "checkpoints"
    tb = str(out / "tb") if _has_tensorboard() else None
    if resume:
        model = load_checkpoint(algo, ckpt_dir / "latest.zip", vec)
        buffer = ckpt_dir / "replay_buffer.pkl"
        if buffer.exists() and hasattr(model, "load_replay_buffer"):
            model.load_replay_buffer(buffer)
        model.tensorboard_log = tb
        return model
    kwargs = {"verbose": 0, "device": "cpu", "seed": cfg.seed, "tensorboard_log": tb,
              **cfg.algorithm_kwargs}
    policy: Any = cfg.policy
    if cfg.multi_agent is not None:
        from multilift.training.multiagent import policy_and_kwargs

        policy, kwargs = policy_and_kwargs(cfg, vec.venv, kwargs)
    try:
        return algo(policy, vec, **kwargs)
    except TypeError as err:
        raise ValueError(f"algorithm_kwargs rejected by {cfg.algorithm}: {err}") from None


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
