"""The files of a training run folder, as ``multilift bench --policy`` finds them.

A run folder (written by ``multilift train``; its record's keys are documented in
:mod:`multilift.training.run_record`) holds ``run.json``, ``model.zip`` once the run has
completed, and ``checkpoints/model_<N>_steps.zip``, one per checkpoint, ``N`` being the
env steps trained. The model a bench flies is the final one if present, else the newest
checkpoint, or the checkpoint chosen with ``--checkpoint N``.
"""

from __future__ import annotations

import re
from pathlib import Path

#: The run record a training run writes in its folder.
RUN_RECORD = "run.json"
#: The final model of a completed stable-baselines3 run.
FINAL_MODEL = "model.zip"
#: The folder of the checkpoints inside a run folder.
CHECKPOINTS = "checkpoints"
#: Keys every run record must hold for a bench to rebuild the env it was trained in.
REQUIRED_KEYS = ("env_id", "env_kwargs", "residual")

_CHECKPOINT = re.compile(r"model_(\d+)_steps\.zip")


def checkpoint_path(run_dir: Path, steps: int) -> Path:
    """The file of the checkpoint taken after ``steps`` env steps."""
    return run_dir / CHECKPOINTS / f"model_{steps}_steps.zip"


def checkpoints(run_dir: Path) -> dict[int, Path]:
    """The run's checkpoints by env steps, oldest first (empty if none)."""
    folder = run_dir / CHECKPOINTS
    found = {}
    if folder.is_dir():
        for path in folder.iterdir():
            match = _CHECKPOINT.fullmatch(path.name)
            if match:
                found[int(match.group(1))] = path
    return dict(sorted(found.items()))


def record_folder(model: Path) -> Path:
    """The folder whose ``run.json`` describes the model file ``model``.

    It is the model's own folder, or the run folder of a file in its ``checkpoints/``.
    """
    folder = model.parent
    if not (folder / RUN_RECORD).is_file() and folder.name == CHECKPOINTS:
        return folder.parent
    return folder


def model_to_fly(run_dir: Path, checkpoint: int | None = None) -> Path:
    """The model file a bench flies for the run folder ``run_dir``.

    Args:
        run_dir: The run folder.
        checkpoint: The env steps of a chosen checkpoint; ``None``: the final model if
            present, else the newest checkpoint.

    Raises:
        ValueError: for a checkpoint the run does not have (listing those it has), or a
            run with no model yet.
    """
    saved = checkpoints(run_dir)
    steps = ", ".join(str(n) for n in saved) or "none yet"
    if checkpoint is not None:
        if checkpoint not in saved:
            raise ValueError(f"--checkpoint {checkpoint}: run {run_dir} has no checkpoint at "
                             f"{checkpoint} steps; its checkpoints (steps): {steps}")
        return saved[checkpoint]
    final = run_dir / FINAL_MODEL
    if final.is_file():
        return final
    if saved:
        return saved[max(saved)]
    raise ValueError(f"--policy {str(run_dir)!r}: no model yet: no {FINAL_MODEL} and no "
                     f"{CHECKPOINTS}/model_<N>_steps.zip (training writes the first "
                     "checkpoint after checkpoint_every steps)")
