"""``summary.md`` of a benchmark: a table per system in the README's units, and why runs failed.

Each system gets its own table, under the env ids its runs flew, one row per (controller,
scenario): how it was flown (fidelity, action level, control rate), mean ± std over the
seeds of the main metrics, converted to the units the README reports (mm for positions and
distances, deg for angles, % for fractions), the successes out of the runs (in recovery
scenarios also the recovery rate), and, for the runs that did not succeed, why (each
run's ``failure_reason``: the termination and its time, or the success criterion that
failed). Columns empty for every row of a system are left out. Runs that lose a
quadrotor get a table of their own (survival and the after-fault metrics,
:func:`fault_table`); the experiments' tables follow.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from multilift.envs.core.system_spec import SYSTEM_SPECS

#: A column of the tables: (metric in results.json, header with its unit, scale from the
#: metric's unit to the header's).
Column = tuple[str, str, float]

CABLE_COLUMNS: tuple[Column, ...] = (
    ("rms_position_error_m", "RMS load error (mm)", 1e3),
    ("max_position_error_m", "max load error (mm)", 1e3),
    ("rms_attitude_error_deg", "RMS attitude error (deg)", 1.0),
    ("rms_angle_error_deg", "RMS angle error (deg)", 1.0),
    ("min_capacity_margin", "min γ (N)", 1.0),
    ("thrust_saturation_fraction", "thrust saturated (%)", 100.0),
    ("min_tension_n", "min tension (N)", 1.0),
    ("hinf_ratio_max", "L2 gain after 1 s", 1.0),
    ("wrench_estimation_error", "RMS wrench estimate error (N)", 1.0),
    ("rms_contact_force_error_n", "RMS contact force error (N)", 1.0),
)
FORMATION_COLUMNS: tuple[Column, ...] = (
    ("convergence_time_s", "convergence time (s)", 1.0),
    ("final_bearing_error", "final bearing error (rad)", 1.0),
    ("fov_violations", "periods out of view", 1.0),
    ("min_distance_m", "min distance (mm)", 1e3),
    ("effort", "effort (m²/s²)", 1.0),
    ("min_rigidity_singular_value", "min σ of B", 1.0),
)
#: Each system's section title, in the order of the sections (the system specs').
SYSTEM_TITLES = {key: spec.title for key, spec in SYSTEM_SPECS.items()}


def mean_std(values: Sequence[Any], scale: float = 1.0) -> str:
    """``mean ± std`` of the values that are not ``None`` (times ``scale``); ``-`` if none."""
    vals = [float(v) * scale for v in values if v is not None]
    if not vals:
        return "-"
    arr = np.asarray(vals)
    if arr.size == 1:
        return f"{arr[0]:.4g}"
    return f"{arr.mean():.4g} ± {arr.std():.2g}"


def failure_text(runs: Sequence[Any]) -> str:
    """Why the runs that did not succeed failed: ``seed 0, 1: reason; seed 2: other``."""
    by_reason: dict[str, list[str]] = {}
    for r in runs:
        if r.metrics.get("success"):
            continue
        reason = r.metrics.get("failure_reason") or "not recorded"
        by_reason.setdefault(str(reason), []).append(str(r.seed))
    return "; ".join(f"seed {', '.join(seeds)}: {reason}"
                     for reason, seeds in by_reason.items()) or "-"


def recovery_rate_text(runs: Sequence[Any]) -> str:
    """The recovery rate of a recovery scenario's runs, ``70 %`` (``-`` outside one)."""
    flags = [bool(r.metrics["recovered"]) for r in runs
             if r.metrics.get("recovered") is not None]
    return f"{100.0 * np.mean(flags):.0f} %" if flags else "-"


def flown_text(runs: Sequence[Any]) -> str:
    """How the runs were flown: ``rigid_body, velocity, 100 Hz`` (each distinct one)."""
    texts = [f"{r.flown['fidelity']}, {r.flown['action_level']}, "
             f"{r.flown['control_rate_hz']:g} Hz" for r in runs]
    return "; ".join(dict.fromkeys(texts))


def system_table(results: Sequence[Any], columns: Sequence[Column]) -> list[str]:
    """Markdown rows of one system: a row per (controller, scenario), in order of first run."""
    groups: dict[tuple[str, str], list[Any]] = {}
    for r in results:
        groups.setdefault((r.controller, r.scenario), []).append(r)
    shown = [c for c in columns
             if any(r.metrics.get(c[0]) is not None for r in results)]
    # Recovery scenarios (evaluation.recovery) add their rate over the seeds.
    recovery = any(r.metrics.get("recovered") is not None for r in results)
    header = ["controller", "scenario", "flown", "seeds", *(h for _, h, _ in shown),
              "success", *(["recovery rate"] if recovery else []), "why not"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for (ctrl, scen), runs in groups.items():
        cells = [ctrl, scen, flown_text(runs), str(len(runs))]
        cells += [mean_std([r.metrics.get(key) for r in runs], scale) for key, _, scale in shown]
        ok = sum(bool(r.metrics.get("success")) for r in runs)
        cells += [f"{ok}/{len(runs)}",
                  *([recovery_rate_text(runs)] if recovery else []), failure_text(runs)]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


#: The loss-of-a-quadrotor table's columns (:mod:`multilift.evaluation.fault_metrics`).
FAULT_COLUMNS: tuple[Column, ...] = (
    ("fault_time_s", "fault at (s)", 1.0),
    ("rms_position_error_after_fault_m", "RMS load error after (mm)", 1e3),
    ("max_position_error_m", "max load error (mm)", 1e3),
    ("min_gamma_after_fault_n", "min γ after, flown (N)", 1.0),
    ("gamma_after_fault_static_n", "γ after, static (N)", 1.0),
)


def fault_table(results: Sequence[Any]) -> list[str]:
    """The runs that lose a quadrotor: survival (no crash) and the after-fault metrics.

    A row per (controller, scenario) of the runs with a ``fault_quadrotor``; empty if none.
    """
    runs = [r for r in results if r.metrics.get("fault_quadrotor") is not None]
    if not runs:
        return []
    groups: dict[tuple[str, str], list[Any]] = {}
    for r in runs:
        groups.setdefault((r.controller, r.scenario), []).append(r)
    header = ["controller", "scenario", "seeds", "survived", *(h for _, h, _ in FAULT_COLUMNS),
              "why not"]
    lines = ["## Loss of a quadrotor", "",
             "Survived: no crash over the episode (the runs' `success`).", "",
             "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for (ctrl, scen), group in groups.items():
        alive = sum(not r.metrics.get("crashed") for r in group)
        cells = [ctrl, scen, str(len(group)), f"{alive}/{len(group)}"]
        cells += [mean_std([r.metrics.get(key) for r in group], scale)
                  for key, _, scale in FAULT_COLUMNS]
        lines.append("| " + " | ".join([*cells, failure_text(group)]) + " |")
    return [*lines, ""]


def summary_markdown(results: Sequence[Any], experiments: dict[str, Any]) -> str:
    """The benchmark's ``summary.md``: a table per system, then the experiments."""
    from multilift.evaluation.experiments import experiments_markdown

    lines = ["# multilift benchmark", ""]
    systems = sorted({r.system for r in results},
                     key=lambda s: list(SYSTEM_TITLES).index(s) if s in SYSTEM_TITLES else 99)
    for system in systems:
        runs = [r for r in results if r.system == system]
        has_load = system not in SYSTEM_SPECS or SYSTEM_SPECS[system].capabilities.has_load
        columns = CABLE_COLUMNS if has_load else FORMATION_COLUMNS
        ids = ", ".join(f"`{i}`" for i in dict.fromkeys(str(r.flown["env_id"]) for r in runs))
        lines += [f"## {SYSTEM_TITLES.get(system, system)}", "", f"Flown in {ids}.", ""]
        lines += [*system_table(runs, columns), ""]
    lines += fault_table(results)
    lines += experiments_markdown(experiments)
    return "\n".join(lines).rstrip("\n") + "\n"
