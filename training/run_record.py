"""The run folder of ``multilift train`` and its record, ``run.json``: the format.

**Where a run goes.** ``--out DIR``; else, with ``--into-policies`` (for the project's
maintainers: it retrains a committed policy), the config's ``policy_dir`` (relative to
the repository the config lies in, the folder above its ``configs/``:
:func:`checkout_of`); else the config's ``out_dir``; else a fresh
``runs/<config stem>-<YYYYmmdd-HHMMSS>/`` in the working directory. A folder that is not
empty is refused unless ``--resume``.

**What it holds.** ``run.json``, written when training starts (``"status":
"in_progress"``) and again at the end (``"completed"``, with the final statistics);
``checkpoints/model_<N>_steps.zip`` after each checkpoint (``N``: env steps trained),
each a model ``multilift bench --policy RUN --checkpoint N`` can fly, and
``checkpoints/latest.zip`` (with ``state.json`` and, for off-policy algorithms, the
replay buffer) that ``--resume`` continues from; ``eval.csv`` (the learning curve);
``model.zip`` once the run has completed; ``tb/`` (TensorBoard, when installed). File
names and the model a bench picks: :mod:`multilift.evaluation.run_files`.

**The keys of ``run.json``** (schema 1; those marked *required* are what ``multilift
bench --policy`` rebuilds the env from, and it refuses a record without them, naming
them; a record may hold more keys, and records written before a key existed load):

- ``env_id`` (*required*): the Gymnasium id trained on, e.g. ``multilift/ACTS-v1``;
- ``env_kwargs`` (*required*): every env keyword argument of the run (an object);
- ``residual`` (*required*, may be ``null``): the residual settings (``controller``,
  ``scale``, ``policy_repeat``, ``gains``) the policy flies on top of;
- ``observation_layout``: the observation's named entries (name, offset, size, owner,
  unit, scale: :func:`~multilift.envs.core.observation_layout.layout_record`); ``bench
  --policy`` refuses an env whose layout differs, naming the first entry (not checked when
  absent; scales only where the record has them);
- ``schema``: 1;
- ``status``: ``in_progress`` or ``completed`` (absent in records older than it);
- ``multi_agent``: the shared-policy block (:mod:`multilift.training.multiagent`), or
  ``null``;
- ``algorithm``: ``PPO``, ``SAC`` or ``TD3`` (the class that loads the model);
- ``model``: the final model's file name in the folder (``model.zip``);
- ``trained_timesteps``: env steps trained (at the start: those of the checkpoint
  resumed, or 0);
- ``wall_time_s``: training wall time across resumes (s);
- ``threads``: the thread plan (:mod:`multilift.training.threads`);
- ``config``: the resolved training config: overrides applied, ``out_dir`` the run
  folder;
- ``config_file``: the YAML the config was read from;
- ``overrides``: the command-line values that replaced the config's (``seed``,
  ``total_timesteps``, ``out``), ``{}`` if none;
- ``git``, ``versions``: git revision and package versions;
- RLlib runs only (``multilift train --backend rllib``, written at the end):
  ``backend`` (``rllib``), ``policies`` (the policy id of each agent), and ``model`` is
  the final RLlib checkpoint's folder (``model``).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from multilift.configs.files import validation_error_to_value_error
from multilift.evaluation.results_io import atomic_write
from multilift.evaluation.run_files import RUN_RECORD

#: Where runs go when neither ``--out`` nor the config's ``out_dir`` names a folder.
RUNS_FOLDER = "runs"
#: The package's folder (the repository's root in a checkout): where a relative
#: ``policy_dir`` lies for a config outside any ``configs/`` folder.
PACKAGE_ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class RunOptions:
    """Command-line options of ``multilift train`` that override the config.

    Attributes:
        out: The run folder (``--out``).
        seed: The seed (``--seed``), >= 0.
        total_timesteps: Env steps to train in all (``--total-timesteps``), > 0.
        into_policies: Write into the config's ``policy_dir`` (``--into-policies``,
            maintainers only).
    """

    out: str | None = None
    seed: int | None = None
    total_timesteps: int | None = None
    into_policies: bool = False

    def overrides(self) -> dict[str, Any]:
        """The values given, as ``run.json`` records them."""
        given = {"seed": self.seed, "total_timesteps": self.total_timesteps, "out": self.out}
        return {k: v for k, v in given.items() if v is not None}


class TrainingInterrupted(KeyboardInterrupt):
    """Ctrl-C during training, after the present model was kept as a checkpoint.

    Attributes:
        run_dir: The run folder.
        checkpoint: The checkpoint kept (``None`` if none could be).
        steps: Env steps trained when interrupted.
    """

    def __init__(self, run_dir: Path, checkpoint: Path | None, steps: int) -> None:
        super().__init__(f"interrupted at {steps} steps")
        self.run_dir, self.checkpoint, self.steps = run_dir, checkpoint, steps


def apply_options(cfg: Any, options: RunOptions, config_path: str | Path,
                  resume: bool) -> Any:
    """The config with the command line's values, ``out_dir`` set to the run folder.

    Raises:
        ValueError: for an invalid override (naming it), ``--out`` with
            ``--into-policies``, ``--into-policies`` without ``policy_dir``, or
            ``--resume`` without a named run folder.
    """
    changes: dict[str, Any] = {k: v for k, v in (("seed", options.seed), (
        "total_timesteps", options.total_timesteps)) if v is not None}
    changes["out_dir"] = str(run_folder(cfg, options, config_path, resume))
    try:
        return type(cfg).model_validate({**cfg.model_dump(), **changes})
    except ValidationError as err:
        raise validation_error_to_value_error(err, "multilift train's options") from None


def checkout_of(config_path: str | Path) -> Path:
    """The repository a training config lies in (the folder above its ``configs/``).

    ``--into-policies`` writes there, so a maintainer retrains into the checkout they run
    from even when the package is installed non-editable; a config outside any
    ``configs/`` folder falls back to the package's own folder.
    """
    for parent in Path(config_path).resolve().parents:
        if parent.name == "configs":
            return parent.parent
    return PACKAGE_ROOT


def run_folder(cfg: Any, options: RunOptions, config_path: str | Path, resume: bool) -> Path:
    """The run folder (see the module docstring: ``--out``, ``policy_dir``, ``out_dir``)."""
    if options.out is not None and options.into_policies:
        raise ValueError("--out and --into-policies both name the run folder; give one")
    if options.out is not None:
        return Path(options.out)
    if options.into_policies:
        if not cfg.policy_dir:
            raise ValueError(f"--into-policies: training config {str(config_path)!r} has no "
                             "policy_dir (the committed run folder it reproduces)")
        # An absolute policy_dir stays as it is.
        return checkout_of(config_path) / cfg.policy_dir
    if cfg.out_dir:
        return Path(cfg.out_dir)
    stem = Path(config_path).stem
    if resume:
        earlier = sorted(str(p) for p in Path(RUNS_FOLDER).glob(f"{stem}-*") if p.is_dir())
        raise ValueError("--resume needs the run folder to continue: give --out RUN"
                         + (f" (runs of this config here: {', '.join(earlier)})" if earlier
                            else ""))
    base = Path(RUNS_FOLDER) / f"{stem}-{time.strftime('%Y%m%d-%H%M%S')}"
    folder, n = base, 1
    while folder.exists():
        n += 1
        folder = base.with_name(f"{base.name}-{n}")
    return folder


def check_run_folder(folder: Path, resume: bool, latest: Path) -> None:
    """Refuse a folder that holds a run unless resuming, and resuming without a checkpoint.

    Raises:
        ValueError: naming the folder and the ways out.
    """
    if resume:
        if not latest.is_file():
            raise ValueError(f"--resume: no checkpoint at {latest}")
        return
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"run folder {folder} is a file; give --out a folder")
    if folder.is_dir() and any(folder.iterdir()):
        raise ValueError(f"run folder {folder} is not empty: continue its run with --resume, "
                         "or train a new run in another folder with --out NEW_FOLDER (or "
                         "delete its files to train it again)")


def make_run_folder(folder: Path) -> Path:
    """Create the run folder and its ``checkpoints/``; return the latter.

    Raises:
        ValueError: if it cannot be created.
    """
    checkpoints = folder / "checkpoints"
    try:
        checkpoints.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"run folder {str(folder)!r} cannot be created: {err}") from None
    return checkpoints


def write_record(folder: Path, record: dict[str, Any]) -> None:
    """Write ``run.json`` into the run folder (atomically)."""
    atomic_write(folder / RUN_RECORD, json.dumps(record, indent=2))


def invocation(status: str, config_path: str | Path, options: RunOptions) -> dict[str, Any]:
    """The keys every backend's record shares: ``status``, ``config_file``, ``overrides``."""
    return {"status": status, "config_file": str(config_path),
            "overrides": options.overrides()}


def sb3_record(cfg: Any, plan: Any, steps: int, wall_s: float,
               invoked: dict[str, Any]) -> dict[str, Any]:
    """The ``run.json`` of a stable-baselines3 run (keys: the module docstring).

    Args:
        cfg: The resolved :class:`~multilift.training.sb3.TrainConfig`.
        plan: Its :class:`~multilift.training.threads.ThreadPlan`.
        steps: Env steps trained.
        wall_s: Training wall time (s).
        invoked: :func:`invocation`'s keys.
    """
    from multilift.envs.core.observation_layout import env_layout_record
    from multilift.evaluation.provenance import git_revision, package_versions

    return {
        "schema": 1, **invoked, "env_id": cfg.env_id, "env_kwargs": cfg.env_kwargs,
        "observation_layout": env_layout_record(cfg.env_id, cfg.env_kwargs),
        "residual": cfg.residual.model_dump() if cfg.residual else None,
        "multi_agent": cfg.multi_agent.model_dump() if cfg.multi_agent else None,
        "algorithm": cfg.algorithm, "model": "model.zip", "trained_timesteps": steps,
        "wall_time_s": wall_s, "threads": plan.describe(), "config": cfg.model_dump(),
        "git": git_revision(), "versions": package_versions(),
    }
