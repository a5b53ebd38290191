"""The learning curve of a training run: held-out evaluations in ``eval.csv``.

Every backend (stable-baselines3's callback, the RLlib loop) flies its present policy
through the benchmark's episode loop (:func:`multilift.evaluation.episodes.fly_episode`)
on the run's held-out seeds and appends one row with the benchmark's metrics.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from multilift.evaluation.results_io import atomic_write

#: Columns of ``eval.csv``, the learning curve of a load team: the load's error and the
#: team's shape (platform attitude of a rigid load, NaN for a point mass; cable or leg
#: angles), means over the seeds.
EVAL_COLUMNS = ("timesteps", "wall_time_s", "rms_position_error_m", "max_rms_position_error_m",
                "crash_fraction", "rms_attitude_error_deg", "rms_angle_error_deg")
#: Columns of a bearing formation's ``eval.csv``: the final RMS bearing error per edge
#: (mean and worst seed), the convergence time (s; NaN for a seed that never converged,
#: counted in ``success_fraction``), crashes and the benchmark's success.
FORMATION_EVAL_COLUMNS = ("timesteps", "wall_time_s", "final_bearing_error",
                          "max_final_bearing_error", "convergence_time_s", "crash_fraction",
                          "success_fraction")


def evaluate(make_env: Callable[[], Any], policy: Any, seeds: Sequence[int], steps: int,
             wall_s: float) -> dict[str, float]:
    """Fly ``policy`` (deterministic) once per seed; the learning curve's row.

    Args:
        make_env: Builds the env the policy flies (one per seed).
        policy: Anything with ``predict`` (:class:`~multilift.evaluation.policies.Policy`).
        seeds: Held-out episode seeds.
        steps: Env steps trained so far.
        wall_s: Training wall time so far (s).
    """
    from multilift.evaluation.episodes import fly_episode

    runs = [fly_episode(make_env(), policy, seed).metrics() for seed in seeds]
    if "final_bearing_error" in runs[0]:
        return _formation_row(runs, steps, wall_s)
    rms, attitude, angle, crashes = [], [], [], 0
    for metrics in runs:
        rms.append(metrics["rms_position_error_m"])
        attitude.append(np.nan if metrics["rms_attitude_error_deg"] is None
                        else metrics["rms_attitude_error_deg"])
        angle.append(metrics["rms_angle_error_deg"])
        crashes += bool(metrics["crashed"])
    return {"timesteps": steps, "wall_time_s": wall_s,
            "rms_position_error_m": float(np.mean(rms)),
            "max_rms_position_error_m": float(np.max(rms)),
            "crash_fraction": crashes / max(1, len(seeds)),
            "rms_attitude_error_deg": float(np.mean(attitude)),
            "rms_angle_error_deg": float(np.mean(angle))}


def _formation_row(runs: Sequence[dict[str, Any]], steps: int, wall_s: float) -> dict[str, float]:
    """The learning curve's row of a bearing formation (:data:`FORMATION_EVAL_COLUMNS`)."""
    final = [np.inf if m["final_bearing_error"] is None else m["final_bearing_error"]
             for m in runs]
    conv = [m["convergence_time_s"] for m in runs if m["convergence_time_s"] is not None]
    return {"timesteps": steps, "wall_time_s": wall_s,
            "final_bearing_error": float(np.mean(final)),
            "max_final_bearing_error": float(np.max(final)),
            "convergence_time_s": float(np.mean(conv)) if conv else float("nan"),
            "crash_fraction": sum(bool(m["crashed"]) for m in runs) / len(runs),
            "success_fraction": sum(bool(m["success"]) for m in runs) / len(runs)}


def append_row(path: Path, row: dict[str, float]) -> None:
    """Append a row to ``eval.csv`` (with its header when the file is new).

    A resumed run whose file has fewer columns (an older version) keeps its header.
    """
    new = not path.exists()
    fields: tuple[str, ...] = tuple(row)
    if not new:
        with open(path, newline="") as fh:
            fields = tuple(next(csv.reader(fh), EVAL_COLUMNS))
    with open(path, "a", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
        if new:
            writer.writeheader()
        writer.writerow(row)


def drop_rows_after(path: Path, steps: int) -> None:
    """Drop the rows of ``eval.csv`` past ``steps``, atomically.

    A run resumed from its checkpoint at ``steps`` evaluates those steps again: the curve
    must not hold them twice.
    """
    if not path.is_file():
        return
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    kept = [row for row in rows if float(row["timesteps"]) <= steps]
    if len(kept) < len(rows):
        text = io.StringIO()
        writer = csv.DictWriter(text, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(kept)
        atomic_write(path, text.getvalue())


def describe(row: dict[str, float], seeds: int) -> str:
    """One line for the progress bar."""
    if "final_bearing_error" in row:
        return (f"  eval @ {int(row['timesteps'])} steps: final bearing error "
                f"{row['final_bearing_error']:.3f} (max {row['max_final_bearing_error']:.3f}), "
                f"converged in {row['convergence_time_s']:.1f} s, success "
                f"{round(row['success_fraction'] * seeds)}/{seeds}, crashes "
                f"{round(row['crash_fraction'] * seeds)}/{seeds}")
    return (f"  eval @ {int(row['timesteps'])} steps: RMS load error "
            f"{row['rms_position_error_m'] * 1000:.1f} mm (max "
            f"{row['max_rms_position_error_m'] * 1000:.1f}), attitude "
            f"{row['rms_attitude_error_deg']:.2f} deg, angles "
            f"{row['rms_angle_error_deg']:.2f} deg, crashes "
            f"{round(row['crash_fraction'] * seeds)}/{seeds}")
