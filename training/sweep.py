"""Sweeps of training runs through Ray Tune (``multilift sweep CONFIG [--ray ADDRESS]``).

A sweep is a base training config (``configs/train/*.yaml``) and a grid of changes to it:
hyperparameters (``algorithm_kwargs.learning_rate``) and domain randomisation (the
scenario a policy trains in, with its ``randomization`` ranges and random
``disturbance``). Every combination is one Tune trial, and a trial is exactly
``multilift train`` (stable-baselines3) on the changed config, in a Ray worker with one
CPU, so its numbers are those of the same run trained here. Its score is the last row of
its learning curve (``eval.csv``, held-out seeds).

Sweep config keys (``configs/sweeps/*.yaml``):

- ``train``: the base training config (a path, relative to the sweep file's folder);
- ``grid``: dotted keys of the training config -> lists of values;
- ``overrides``: dotted keys -> one value, for every trial (e.g. a shorter
  ``total_timesteps``);
- ``metric`` (a column of ``eval.csv``) and ``mode`` (``min`` or ``max``);
- ``out_dir``: Tune's experiment (``tune/``), each trial's run folder inside its trial
  folder, and the sweep's table ``sweep.json`` / ``sweep.csv`` (best first).

``--resume`` restores an interrupted sweep: finished trials are kept, unfinished ones
continue from their own last training checkpoint.
"""

from __future__ import annotations

import copy
import csv
import io
import itertools
import json
import shutil
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import Field, ValidationError

from multilift.configs.files import validation_error_to_value_error
from multilift.configs.strict_model import StrictModel
from multilift.evaluation.ray_session import LOCAL, import_ray, ray_session
from multilift.evaluation.results_io import atomic_write
from multilift.training.learning_curve import EVAL_COLUMNS

#: Tune's experiment folder inside the sweep's ``out_dir``.
EXPERIMENT = "tune"


class SweepConfig(StrictModel):
    """A sweep (see the module docstring)."""

    train: str
    grid: dict[str, list[Any]] = Field(min_length=1)
    overrides: dict[str, Any] = Field(default_factory=dict)
    metric: Literal[EVAL_COLUMNS[2:]] = "rms_position_error_m"  # type: ignore[valid-type]
    mode: Literal["min", "max"] = "min"
    out_dir: str


def set_dotted(cfg: dict[str, Any], key: str, value: Any) -> None:
    """Set ``cfg["a"]["b"] = value`` for ``key="a.b"`` (creating the mappings on the way).

    Raises:
        ValueError: if a part of the key is not a mapping.
    """
    *parents, last = key.split(".")
    node = cfg
    for part in parents:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ValueError(f"sweep key {key!r}: {part!r} is not a mapping in the config")
    node[last] = value


def trial_config(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """The base training config with a trial's dotted changes applied (a copy)."""
    cfg = copy.deepcopy(base)
    for key, value in changes.items():
        set_dotted(cfg, key, copy.deepcopy(value))
    return cfg


def load_sweep(path: str | Path) -> tuple[SweepConfig, dict[str, Any]]:
    """The sweep and its base training config (a mapping), validated.

    Every trial's training config is validated here, before Ray starts.

    Raises:
        ValueError: for a missing file, bad fields or a trial config that is invalid.
    """
    from multilift.training.sb3 import TrainConfig, load_train_config

    p = Path(path)
    if not p.is_file():
        raise ValueError(f"sweep config {str(path)!r} not found")
    try:
        sweep = SweepConfig.model_validate(yaml.safe_load(p.read_text(encoding="utf-8")))
    except ValidationError as err:
        raise validation_error_to_value_error(err, f"sweep config {path}") from None
    except yaml.YAMLError as err:
        raise ValueError(f"sweep config {str(path)!r} is not valid YAML: {err}") from None
    base_path = _base_path(p, sweep.train)
    load_train_config(base_path)  # the base is a valid training config
    base = yaml.safe_load(base_path.read_text(encoding="utf-8"))
    for changes in trials(sweep):
        try:
            TrainConfig.model_validate(trial_config(base, changes))
        except ValidationError as err:
            raise validation_error_to_value_error(
                err, f"trial {changes} of sweep {path}") from None
    return sweep, base


def _base_path(sweep_path: Path, train: str) -> Path:
    """Where the base training config is: beside the sweep file, or as given."""
    for candidate in (sweep_path.parent / train, Path(train)):
        if candidate.is_file():
            return candidate
    raise ValueError(f"sweep config {sweep_path}: train config {train!r} not found (beside "
                     "the sweep file or from here)")


def trials(sweep: SweepConfig) -> list[dict[str, Any]]:
    """Every combination of the grid, with the overrides: the dotted changes of each trial."""
    keys = list(sweep.grid)
    return [{**sweep.overrides, **dict(zip(keys, values, strict=True))}
            for values in itertools.product(*(sweep.grid[k] for k in keys))]


def run_trial(params: dict[str, Any], base: dict[str, Any], keys: list[str],
              overrides: dict[str, Any]) -> dict[str, float]:
    """One Tune trial: ``multilift train`` on the changed config in the trial's folder.

    ``params`` holds the trial's grid values under ``p0, p1, ...`` (the order of ``keys``).
    A restarted trial resumes from its run's last checkpoint.
    """
    from ray import tune

    from multilift.training.sb3 import train_from_config

    changes = {**overrides, **{k: params[f"p{i}"] for i, k in enumerate(keys)}}
    folder = Path(tune.get_context().get_trial_dir())
    cfg = trial_config(base, changes)
    cfg["out_dir"] = str(folder / "run")
    path = folder / "train.yaml"
    atomic_write(path, yaml.safe_dump(cfg))
    resume = (folder / "run" / "checkpoints" / "state.json").is_file()
    if not resume:  # a restarted trial that kept no checkpoint starts again
        shutil.rmtree(folder / "run", ignore_errors=True)
    train_from_config(path, resume=resume, progress=False)
    with open(folder / "run" / "eval.csv", newline="") as fh:
        last = list(csv.DictReader(fh))[-1]
    row = {k: float(v) for k, v in last.items()}
    tune.report(row)
    return row


def run_sweep(path: str | Path, address: str | None = None, resume: bool = False,
              progress: bool = True) -> list[dict[str, Any]]:
    """Run (or resume) the sweep at ``path`` on Ray Tune; write ``sweep.json`` and ``.csv``.

    Args:
        path: The sweep config.
        address: A Ray cluster address (``None``: a local instance).
        resume: Restore the interrupted sweep in ``out_dir``.
        progress: Show Tune's progress table.

    Returns:
        One row per trial, best first: its changes, its metrics and its run folder.

    Raises:
        ValueError: for an invalid sweep, or ``--resume`` with no sweep to restore.
        RuntimeError: if Ray is missing, unreachable, or a trial failed.
    """
    import_ray()
    sweep, base = load_sweep(path)
    out = Path(sweep.out_dir).resolve()
    experiment = out / EXPERIMENT
    keys = list(sweep.grid)
    with ray_session(address or LOCAL):
        from ray import tune

        trainable = tune.with_resources(
            tune.with_parameters(run_trial, base=base, keys=keys, overrides=sweep.overrides),
            {"cpu": 1})
        if resume:
            if not tune.Tuner.can_restore(str(experiment)):
                raise ValueError(f"--resume: no sweep to restore at {experiment}")
            tuner = tune.Tuner.restore(str(experiment), trainable, resume_errored=True)
        else:
            space = {f"p{i}": tune.grid_search(sweep.grid[k]) for i, k in enumerate(keys)}
            tuner = tune.Tuner(
                trainable, param_space=space,
                tune_config=tune.TuneConfig(metric=sweep.metric, mode=sweep.mode),
                run_config=tune.RunConfig(name=EXPERIMENT, storage_path=str(out),
                                          verbose=1 if progress else 0))
        grid = tuner.fit()
    rows: list[dict[str, Any]] = []
    for result in (grid[i] for i in range(len(grid))):
        if result.error is not None:
            raise RuntimeError(f"a trial of sweep {path} failed: {result.error}")
        changes = {k: result.config[f"p{i}"] for i, k in enumerate(keys)}
        rows.append({"changes": changes,
                     "metrics": {k: result.metrics[k] for k in EVAL_COLUMNS},
                     "run": str(Path(result.path) / "run")})
    rows.sort(key=lambda r: r["metrics"][sweep.metric], reverse=sweep.mode == "max")
    _write_table(out, sweep, rows)
    return rows


def _write_table(out: Path, sweep: SweepConfig, rows: list[dict[str, Any]]) -> None:
    """``sweep.json`` (the sweep and every trial) and ``sweep.csv`` (one row per trial)."""
    atomic_write(out / "sweep.json", json.dumps(
        {"schema": 1, "sweep": sweep.model_dump(), "trials": rows}, indent=2))
    text = io.StringIO()
    writer = csv.writer(text)
    writer.writerow([*sweep.grid, *EVAL_COLUMNS, "run"])
    for r in rows:
        writer.writerow([json.dumps(r["changes"][k]) for k in sweep.grid]
                        + [r["metrics"][k] for k in EVAL_COLUMNS] + [r["run"]])
    atomic_write(out / "sweep.csv", text.getvalue())
