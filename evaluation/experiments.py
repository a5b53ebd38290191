"""The papers' limit experiments, reproduced in simulation.

- ``acts/dynamic-limit`` (ACTS paper, "Dynamic Trajectory"): 0.65 kg load, a lateral
  sinusoid whose peak acceleration is raised step by step until the team fails (crash
  or more than :data:`FAIL_POSITION_ERROR_M` from the reference), for several cable
  configurations. The paper saw failures between 0.8 and 1.1 m/s^2.
- ``acts/wrench-limit`` (ACTS paper, "Wrench Analysis - Results"): for loads 1.15 to
  2.15 kg, theta of the symmetric configuration is raised slowly (a quintic ramp over
  :data:`RAMP_TIME_S`) until the team loses control; theta_crash is reported beside
  theta(gamma = 0) from the wrench library and beside the paper's table.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Mapping, Sequence
from contextlib import closing
from typing import Any

import numpy as np
from tqdm import tqdm

from multilift.evaluation.episodes import run_episode
from multilift.evaluation.paper_tables import ACTS_WRENCH_TABLE

#: Distance (m) from the reference that counts as loss of control.
FAIL_POSITION_ERROR_M = 0.3
DYNAMIC_THETAS_DEG = (35.0, 45.0, 55.0)
DYNAMIC_ACCELERATIONS = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0)
DYNAMIC_AMPLITUDE_M = 0.5
WRENCH_LOADS_KG = tuple(row[0] for row in ACTS_WRENCH_TABLE)
#: The paper's theta_crash and theta(gamma = 0) per load (deg).
PAPER_THETA_CRASH_DEG = {row[0]: row[3] for row in ACTS_WRENCH_TABLE}
PAPER_THETA_ZERO_DEG = {row[0]: row[2] for row in ACTS_WRENCH_TABLE}
RAMP_START_DEG, RAMP_END_DEG, RAMP_TIME_S = 25.0, 85.0, 90.0
#: Loss of control in the wrench-limit ramp: load 5 cm or a cable 3 deg off its reference.
LOSS_POSITION_M, LOSS_ANGLE_DEG = 0.05, 3.0


def _symmetric(theta_deg: float, z: float = 1.0) -> list[float]:
    return [0.0, 0.0, z, 0.0, theta_deg, 120.0, theta_deg, 240.0, theta_deg]


def _failure_index(
    result: Any, position_m: float = FAIL_POSITION_ERROR_M, angle_deg: float = np.inf
) -> int | None:
    """First step of lost control; ``None`` if control was never lost.

    Lost control: the load ``position_m`` from its reference, a cable angle ``angle_deg``
    from its own, or (at the last step) a crash.
    """
    rec = result.recorder
    err = np.asarray(rec.position_error)
    angles = np.abs(np.rad2deg(np.asarray(rec.coordinate_error)[:, rec.angle_mask]))
    over = np.nonzero((err > position_m) | (angles.max(axis=1) > angle_deg))[0]
    if over.size:
        return int(over[0])
    return len(err) - 1 if result.metrics["crashed"] else None


def dynamic_limit_row(theta: float, seed: int = 0) -> dict[str, Any]:
    """One row of ``acts/dynamic-limit``: the first failing peak load acceleration.

    Args:
        theta: Cable angle of the symmetric configuration (deg).
        seed: Episode seed.
    """
    fail_acc, last_ok, ok_gamma, fail_gamma = None, None, None, None
    for acc in DYNAMIC_ACCELERATIONS:
        freq = np.sqrt(acc / DYNAMIC_AMPLITUDE_M) / (2 * np.pi)
        scenario = {
            "base": "dynamic-limit",
            "name": f"acts/dynamic-limit-{theta:g}deg-{acc:g}",
            "task": {
                "center": _symmetric(theta),
                "amplitude": [DYNAMIC_AMPLITUDE_M] + [0.0] * 8,
                "frequency_hz": [float(freq)] + [0.0] * 8,
                # Start at an extreme, at rest: only the acceleration steps at t = 0.
                "phase_deg": [90.0] + [0.0] * 8,
            },
        }
        res = run_episode("acts", "backstepping", scenario, seed)
        idx = _failure_index(res)
        if idx is not None:
            fail_acc = acc
            # Was the reference still inside the wrench set where control was lost?
            gamma = np.asarray(res.recorder.capacity_margin[: idx + 1])
            fail_gamma = float(np.nanmin(gamma))
            break
        last_ok, ok_gamma = acc, res.metrics["min_capacity_margin"]
    return {
        "theta_deg": theta, "max_ok_acceleration_m_s2": last_ok,
        "min_gamma_ok_run_n": ok_gamma if last_ok is not None else None,
        "fail_acceleration_m_s2": fail_acc,
        "min_gamma_before_failure_n": fail_gamma if fail_acc is not None else None,
        "paper_fail_range_m_s2": "0.8-1.1",
    }


def dynamic_limit(seed: int = 0, progress: bool = False) -> list[dict[str, Any]]:
    """Peak load acceleration at which backstepping first fails, per configuration."""
    return [dynamic_limit_row(theta, seed) for theta in
            tqdm(DYNAMIC_THETAS_DEG, desc="dynamic-limit", disable=not progress)]


def wrench_limit_row(mass: float, seed: int = 0) -> dict[str, Any]:
    """One row of ``acts/wrench-limit``: theta_crash beside theta(gamma = 0) and the paper.

    Args:
        mass: Load mass (kg).
        seed: Episode seed.
    """
    from multilift.configs.schema import load_system_config
    from multilift.envs.models.wrench import symmetric_theta_at_zero_margin

    scenario = {
        "base": "hover",
        "name": f"acts/wrench-limit-{mass:g}kg",
        "control_rate_hz": 100,
        "payload_mass": mass,
        "task": {
            "kind": "quintic", "duration_s": RAMP_TIME_S + 2.0,
            "center": _symmetric(RAMP_START_DEG), "goal": _symmetric(RAMP_END_DEG),
            "move_time_s": RAMP_TIME_S, "start_time_s": 1.0,
            "initial_noise": [0.0] * 9,
        },
    }
    res = run_episode("acts", "backstepping", scenario, seed)
    idx = _failure_index(res, LOSS_POSITION_M, LOSS_ANGLE_DEG)
    theta_ref = np.rad2deg(np.asarray(res.recorder.reference)[:, 4])
    theta_crash = float(theta_ref[idx]) if idx is not None else None
    cfg = load_system_config("acts", load={"mass": mass})
    theta_zero = symmetric_theta_at_zero_margin(cfg)
    return {
        "mass_kg": mass,
        "theta_crash_deg": theta_crash,
        "theta_gamma_zero_deg": theta_zero,
        "error_deg": None if theta_crash is None or theta_zero is None
        else theta_zero - theta_crash,
        "paper_theta_crash_deg": PAPER_THETA_CRASH_DEG[mass],
        "paper_theta_gamma_zero_deg": PAPER_THETA_ZERO_DEG[mass],
    }


def wrench_limit(seed: int = 0, progress: bool = False) -> list[dict[str, Any]]:
    """theta_crash in flight beside theta(gamma = 0) and the paper's table, per load."""
    return [wrench_limit_row(mass, seed) for mass in
            tqdm(WRENCH_LOADS_KG, desc="wrench-limit", disable=not progress)]


#: Each experiment: the function of one of its rows, and the value of each row.
EXPERIMENTS: dict[str, tuple[Callable[[float], dict[str, Any]], tuple[float, ...]]] = {
    "acts/dynamic-limit": (dynamic_limit_row, DYNAMIC_THETAS_DEG),
    "acts/wrench-limit": (wrench_limit_row, WRENCH_LOADS_KG),
}


def experiment_rows(entry: str | Mapping[str, Any]) -> tuple[str, tuple[float, ...]]:
    """An experiment of a suite and the values of the rows to run.

    Args:
        entry: A name (every row of :data:`EXPERIMENTS`), or ``{"name": ..., "values":
            [...]}``: only those rows (each one of the experiment's own values).

    Raises:
        ValueError: an unknown name, or a value that is not one of the experiment's.
    """
    name = entry if isinstance(entry, str) else str(entry.get("name"))
    if name not in EXPERIMENTS:
        raise ValueError(f"experiment {name!r} unknown; known: {sorted(EXPERIMENTS)}")
    ladder = EXPERIMENTS[name][1]
    if isinstance(entry, str) or entry.get("values") is None:
        return name, ladder
    values = tuple(float(v) for v in entry["values"])
    wrong = [v for v in values if v not in ladder]
    if wrong or not values:
        raise ValueError(f"experiment {name!r}: values {list(values)} must be some of "
                         f"{list(ladder)}")
    return name, values


def run_experiments(
    entries: Sequence[str | Mapping[str, Any]], systems: Sequence[str] | None, progress: bool,
    ray_address: str | None = None, workers: int = 1,
) -> dict[str, Any]:
    """Run the suite's experiments (filtered by system), row by row.

    Args:
        entries: Experiments as :func:`experiment_rows` reads them: names (keys of
            :data:`EXPERIMENTS`), or ``{"name", "values"}`` for some of the rows.
        systems: Only the experiments of these systems (``None``: all).
        progress: Show a progress bar over the rows.
        ray_address: Fly each row as a Ray task
            (:func:`~multilift.evaluation.ray_bench.ray_imap`); ``None`` flies them here.
            The rows are the same either way.
        workers: Without Ray, run the rows in this many local processes
            (:func:`~multilift.evaluation.process_pool.pool_imap`); 1: here, one by one.
    """
    selected = [experiment_rows(entry) for entry in entries]
    selected = [(name, values) for name, values in selected
                if not systems or name.partition("/")[0] in systems]
    calls = [(name, EXPERIMENTS[name][0], value) for name, values in selected
             for value in values]
    rows: list[dict[str, Any] | None] = [None] * len(calls)
    done: Generator[tuple[int, dict[str, Any]], None, None]
    if ray_address is None and workers > 1:
        from multilift.evaluation.process_pool import pool_imap

        done = pool_imap([(fn, (value,)) for _, fn, value in calls], workers)
    elif ray_address is None:
        done = ((i, fn(value)) for i, (_, fn, value) in enumerate(calls))
    else:
        from multilift.evaluation.ray_bench import ray_imap

        done = ray_imap([(fn, (value,)) for _, fn, value in calls], ray_address)
    with closing(done), tqdm(total=len(calls), desc="experiments",
                             disable=not progress) as bar:
        for i, result in done:
            rows[i] = result
            bar.update()
    out: dict[str, Any] = {name: [] for name, _ in selected}
    for (name, _, _), row in zip(calls, rows, strict=True):
        out[name].append(row)
    return out


def _cell(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def experiments_markdown(results: dict[str, Any]) -> list[str]:
    """Markdown tables of the experiments' rows."""
    lines: list[str] = []
    for name, rows in results.items():
        if not rows:
            continue
        lines += [f"## {name}", ""]
        keys = list(rows[0])
        lines += ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
        lines += ["| " + " | ".join(_cell(r[k]) for k in keys) + " |" for r in rows]
        lines.append("")
    return lines
