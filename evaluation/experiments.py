"""The papers' limit experiments, reproduced in simulation.

- ``acts/dynamic-limit`` (ACTS paper, "Dynamic Trajectory"): 0.65 kg load, a lateral
  sinusoid whose peak acceleration is raised step by step until the team fails (crash
  or more than :data:`FAIL_POSITION_ERROR_M` from the reference), for several cable
  configurations. The paper saw failures between 0.8 and 1.1 m/s^2.
- ``acts/wrench-limit`` (ACTS paper, "Wrench Analysis - Results"): for loads 1.15 to
  2.15 kg, theta of the symmetric configuration is raised slowly (a quintic ramp over
  :data:`RAMP_TIME_S`) until the team loses control; theta_crash is reported beside
  theta(gamma = 0) from the wrench library and beside the paper's table.

Any flyer takes part (:data:`Flyer`): a baseline of the ACTS (``backstepping``,
``backstepping-gamma``) or a trained policy (``policy:RUN``, flown in the env it was
trained in, on the experiment's references); each row names it in ``controller``. The
dynamic-limit rows also give what the wrench analysis allows: the best gamma any shape
of the tilted cone family reaches (:func:`~multilift.envs.models.wrench.shapes.best_shape`,
the same family and bounds as ``backstepping-gamma``'s shaper) at the row's accelerations,
and the highest peak acceleration at which that best gamma is still >= 0.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Mapping, Sequence
from contextlib import closing
from functools import cache
from typing import Any, Union

import numpy as np
from tqdm import tqdm

from multilift.evaluation.episodes import run_episode, run_policy_episode
from multilift.evaluation.paper_tables import ACTS_WRENCH_TABLE
from multilift.evaluation.policies import PolicySource
from multilift.evaluation.results_io import EpisodeResult

#: Who flies an experiment: a registered baseline's name, or a trained policy.
Flyer = Union[str, PolicySource]  # noqa: UP007 - a runtime alias

#: Distance (m) from the reference that counts as loss of control.
FAIL_POSITION_ERROR_M = 0.3
DYNAMIC_THETAS_DEG = (35.0, 45.0, 55.0)
#: Peak load accelerations (m/s^2), up to past what backstepping-gamma survives.
DYNAMIC_ACCELERATIONS = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0)
DYNAMIC_AMPLITUDE_M = 0.5
DYNAMIC_PAYLOAD_KG = 0.65
#: The dynamic-limit shapes' azimuths (deg) with their (unused here) angles.
_HOME_ANGLES = ((0.0, 0.0), (120.0, 0.0), (240.0, 0.0))
WRENCH_LOADS_KG = tuple(row[0] for row in ACTS_WRENCH_TABLE)
#: The paper's theta_crash and theta(gamma = 0) per load (deg).
PAPER_THETA_CRASH_DEG = {row[0]: row[3] for row in ACTS_WRENCH_TABLE}
PAPER_THETA_ZERO_DEG = {row[0]: row[2] for row in ACTS_WRENCH_TABLE}
PAPER_MAX_GAMMA_N = {row[0]: row[1] for row in ACTS_WRENCH_TABLE}
RAMP_START_DEG, RAMP_END_DEG, RAMP_TIME_S = 25.0, 85.0, 90.0
#: Loss of control in the wrench-limit ramp: load 5 cm or a cable 3 deg off its reference.
LOSS_POSITION_M, LOSS_ANGLE_DEG = 0.05, 3.0


def _symmetric(theta_deg: float, z: float = 1.0) -> list[float]:
    return [0.0, 0.0, z, 0.0, theta_deg, 120.0, theta_deg, 240.0, theta_deg]


def failure_index(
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


@cache
def _policy_run(source: PolicySource) -> Any:
    return source.load()


def flyer_name(flyer: Flyer) -> str:
    """The row label of a flyer: the baseline's name, or ``policy:<run>``."""
    return flyer if isinstance(flyer, str) else str(_policy_run(flyer).name)


def _chooses_shape(flyer: Flyer) -> bool:
    """Whether the flyer picks its own cable angles (a baseline that says so)."""
    from multilift.controllers.registry import get_controller_spec

    return isinstance(flyer, str) and get_controller_spec(flyer).chooses_shape


def _fly(flyer: Flyer, scenario: dict[str, Any], seed: int) -> EpisodeResult:
    if isinstance(flyer, str):
        return run_episode("acts", flyer, scenario, seed)
    return run_policy_episode(_policy_run(flyer), scenario, seed)


def _thetas_at(result: EpisodeResult, idx: int) -> list[float]:
    """The measured cable angles theta_i (deg) at step ``idx``."""
    actual = np.asarray(result.recorder.actual)[idx]
    return [round(float(v), 2) for v in np.rad2deg(actual[4::2])]


def dynamic_scenario(theta: float, acc: float) -> dict[str, Any]:
    """The ``acts/dynamic-limit`` scenario at cable angle ``theta`` (deg), peak ``acc`` (m/s^2)."""
    freq = np.sqrt(acc / DYNAMIC_AMPLITUDE_M) / (2 * np.pi)
    return {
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


@cache
def _shape_family() -> Any:
    """The tilted cone family of the dynamic-limit load, with the shaper's bounds."""
    from multilift.configs.schema import load_system_config
    from multilift.controllers.acts_backstepping_gamma import ShaperSettings, default_settings
    from multilift.envs.models.cable_system import CableSystemModel
    from multilift.envs.models.wrench.shapes import ShapeFamily

    cfg = load_system_config("acts", load={"mass": DYNAMIC_PAYLOAD_KG})
    bounds = ShaperSettings.model_validate(default_settings()).bounds()
    return ShapeFamily.from_model(CableSystemModel.from_config(cfg),
                                  np.radians([phi for phi, _ in _HOME_ANGLES]), bounds)


def best_gamma(acc: float) -> float:
    """The best gamma (N) any shape of the family reaches at peak acceleration ``acc``.

    The worse of the two peaks of the lateral sinusoid (+x and -x).
    """
    from multilift.envs.models.wrench.shapes import best_shape

    fam = _shape_family()
    return min(best_shape(fam, [sign * acc, 0.0, 0.0], n_grid=17, refinements=3)[2]
               for sign in (1.0, -1.0))


@cache
def analysis_limit() -> float:
    """The highest peak acceleration (m/s^2) at which :func:`best_gamma` is still >= 0."""
    from scipy.optimize import brentq

    return float(brentq(best_gamma, 0.0, 20.0, xtol=1e-3))


def dynamic_limit_row(theta: float, seed: int = 0, controller: Flyer = "backstepping"
                      ) -> dict[str, Any]:
    """One row of ``acts/dynamic-limit``: the first failing peak load acceleration.

    Args:
        theta: Cable angle of the symmetric configuration (deg): the shape flown (a
            controller that chooses its shape starts there).
        seed: Episode seed.
        controller: Who flies (:data:`Flyer`).
    """
    fail_acc, last_ok, ok_gamma, fail_gamma, fail_thetas = None, None, None, None, None
    for acc in DYNAMIC_ACCELERATIONS:
        res = _fly(controller, dynamic_scenario(theta, acc), seed)
        idx = failure_index(res)
        if idx is not None:
            fail_acc = acc
            # Was the reference still inside the wrench set where control was lost?
            gamma = np.asarray(res.recorder.capacity_margin[: idx + 1])
            fail_gamma = float(np.nanmin(gamma))
            fail_thetas = _thetas_at(res, idx)
            break
        last_ok, ok_gamma = acc, res.metrics["min_capacity_margin"]
    return {
        "controller": flyer_name(controller),
        "theta_deg": theta, "max_ok_acceleration_m_s2": last_ok,
        "min_gamma_ok_run_n": ok_gamma if last_ok is not None else None,
        "fail_acceleration_m_s2": fail_acc,
        "min_gamma_before_failure_n": fail_gamma,
        "theta_at_failure_deg": fail_thetas,
        "best_gamma_at_max_ok_n": None if last_ok is None else best_gamma(last_ok),
        "best_gamma_at_fail_n": None if fail_acc is None else best_gamma(fail_acc),
        "analysis_limit_m_s2": analysis_limit(),
        "paper_fail_range_m_s2": "0.8-1.1",
    }


def dynamic_limit(seed: int = 0, progress: bool = False,
                  controller: Flyer = "backstepping") -> list[dict[str, Any]]:
    """Peak load acceleration at which ``controller`` first fails, per configuration."""
    return [dynamic_limit_row(theta, seed, controller) for theta in
            tqdm(DYNAMIC_THETAS_DEG, desc="dynamic-limit", disable=not progress)]


def wrench_limit_row(mass: float, seed: int = 0, controller: Flyer = "backstepping"
                     ) -> dict[str, Any]:
    """One row of ``acts/wrench-limit``: theta_crash beside theta(gamma = 0) and the paper.

    A controller that chooses its own cable angles (``backstepping-gamma``) loses
    control only by the load's position: its cables leave the ramp on purpose.

    Args:
        mass: Load mass (kg).
        seed: Episode seed.
        controller: Who flies (:data:`Flyer`).
    """
    from multilift.configs.schema import load_system_config
    from multilift.envs.models.cable_system import CableSystemModel
    from multilift.envs.models.wrench import best_configuration, symmetric_theta_at_zero_margin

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
    res = _fly(controller, scenario, seed)
    angle = np.inf if _chooses_shape(controller) else LOSS_ANGLE_DEG
    idx = failure_index(res, LOSS_POSITION_M, angle)
    theta_ref = np.rad2deg(np.asarray(res.recorder.reference)[:, 4])
    theta_crash = float(theta_ref[idx]) if idx is not None else None
    cfg = load_system_config("acts", load={"mass": mass})
    theta_zero = symmetric_theta_at_zero_margin(cfg)
    max_gamma = best_configuration(CableSystemModel.from_config(cfg))[1]
    gamma = np.asarray(res.recorder.capacity_margin)
    return {
        "controller": flyer_name(controller),
        "mass_kg": mass,
        "max_gamma_n": float(max_gamma),
        "theta_crash_deg": theta_crash,
        "theta_gamma_zero_deg": theta_zero,
        "error_deg": None if theta_crash is None or theta_zero is None
        else theta_zero - theta_crash,
        "gamma_at_failure_n": None if idx is None else float(gamma[idx]),
        "theta_at_failure_deg": None if idx is None else _thetas_at(res, idx),
        "paper_max_gamma_n": PAPER_MAX_GAMMA_N[mass],
        "paper_theta_crash_deg": PAPER_THETA_CRASH_DEG[mass],
        "paper_theta_gamma_zero_deg": PAPER_THETA_ZERO_DEG[mass],
    }


def wrench_limit(seed: int = 0, progress: bool = False,
                 controller: Flyer = "backstepping") -> list[dict[str, Any]]:
    """theta_crash in flight beside theta(gamma = 0) and the paper's table, per load."""
    return [wrench_limit_row(mass, seed, controller) for mass in
            tqdm(WRENCH_LOADS_KG, desc="wrench-limit", disable=not progress)]


#: Each experiment: the function of one of its rows, and the value of each row.
EXPERIMENTS: dict[str, tuple[Callable[..., dict[str, Any]], tuple[float, ...]]] = {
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
    flyers: Sequence[Flyer] = ("backstepping",),
) -> dict[str, Any]:
    """Run the suite's experiments (filtered by system), row by row, for each flyer.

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
        flyers: Who flies every row (:data:`Flyer`: ACTS baselines, trained policies);
            each experiment's table holds the rows of each flyer in turn.
    """
    selected = [experiment_rows(entry) for entry in entries]
    selected = [(name, values) for name, values in selected
                if not systems or name.partition("/")[0] in systems]
    calls = [(name, EXPERIMENTS[name][0], (value, 0, flyer)) for name, values in selected
             for flyer in flyers for value in values]
    rows: list[dict[str, Any] | None] = [None] * len(calls)
    done: Generator[tuple[int, dict[str, Any]], None, None]
    if ray_address is None and workers > 1:
        from multilift.evaluation.process_pool import pool_imap

        done = pool_imap([(fn, args) for _, fn, args in calls], workers)
    elif ray_address is None:
        done = ((i, fn(*args)) for i, (_, fn, args) in enumerate(calls))
    else:
        from multilift.evaluation.ray_bench import ray_imap

        done = ray_imap([(fn, args) for _, fn, args in calls], ray_address)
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
    if isinstance(v, list):
        return "/".join(_cell(x) for x in v)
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
