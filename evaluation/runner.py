"""Benchmark runner: controllers x scenarios x seeds, with results table and plots.

``run_benchmark`` is the project's main job (``multilift bench``). It writes into the
output folder:

- ``results.json``: ``{"schema": 1, "runs": [{"system", "controller", "scenario",
  "seed", "metrics"}], "experiments": {...}, "config": ..., "versions": ..., "git": ...}``;
- ``results.csv``: one row per run;
- ``summary.md``: mean +- std per controller and scenario, and the experiments' tables;
- ``plots/``: tracking of the load and of the cable coordinates, error histograms;
- ``videos/`` with ``video=True``.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml
from tqdm import tqdm

from multilift.controllers.registry import get_controller_spec
from multilift.envs.registration import ENV_IDS
from multilift.evaluation.metrics import RunRecorder
from multilift.evaluation.policies import ControllerPolicy, Policy
from multilift.evaluation.provenance import git_revision, package_versions

SYSTEM_IDS = {"acts": "multilift/ACTS-v0", "flycrane": "multilift/FlyCrane-v0"}
#: Analyses the runner asks each system's env for (they cost time, so envs skip them).
DIAGNOSTICS = {
    "acts": {"compute_capacity_margin": True},
    "flycrane": {"compute_capacity_margin": True, "compute_hinf": True},
}
#: Metrics shown in summary.md (all are in results.json).
SUMMARY_METRICS = (
    "rms_position_error_m", "max_position_error_m", "rms_attitude_error_deg",
    "rms_angle_error_deg", "min_capacity_margin", "thrust_saturation_fraction",
    "min_tension_n", "hinf_ratio_max", "success",
)


@dataclass
class EpisodeResult:
    """One run: its identity, metrics and time series."""

    system: str
    controller: str
    scenario: str
    seed: int
    metrics: dict[str, Any]
    recorder: RunRecorder

    def row(self) -> dict[str, Any]:
        """The results.json entry."""
        return {
            "system": self.system, "controller": self.controller,
            "scenario": self.scenario, "seed": self.seed, "metrics": self.metrics,
        }


def default_suite() -> dict[str, Any]:
    """The shipped default suite (``configs/bench.yaml``)."""
    ref = resources.files("multilift.configs").joinpath("bench.yaml")
    return yaml.safe_load(ref.read_text(encoding="utf-8"))


def make_env(system: str, scenario: str | dict[str, Any], action_level: str,
             **kwargs: Any) -> gym.Env:
    """Make the env of ``system`` for a scenario at an action level."""
    if system not in SYSTEM_IDS or SYSTEM_IDS[system] not in ENV_IDS:
        raise ValueError(f"system {system!r} is unknown; known: {sorted(SYSTEM_IDS)}")
    return gym.make(SYSTEM_IDS[system], scenario=scenario, action_level=action_level, **kwargs)


def run_episode(
    system: str,
    controller: str,
    scenario: str | dict[str, Any],
    seed: int,
    policy: Policy | None = None,
    env_kwargs: dict[str, Any] | None = None,
    frames: list[np.ndarray] | None = None,
    label: str | None = None,
) -> EpisodeResult:
    """Fly one episode of ``controller`` (or of a learned ``policy``) and measure it.

    Args:
        system: ``acts`` or ``flycrane``.
        controller: A registered baseline; with ``policy`` it only names the run and
            fixes the action level.
        scenario: Scenario name or dict.
        seed: Episode seed.
        policy: A learned policy with ``predict``; ``None`` flies the baseline.
        env_kwargs: Extra env arguments.
        frames: If given, rendered frames (rgb) are appended at about 30 fps.
        label: Name of the run's controller in the results (default ``controller``).
    """
    spec = get_controller_spec(controller)
    kwargs = {**DIAGNOSTICS.get(system, {}), **(env_kwargs or {})}
    if frames is not None:
        kwargs["render_mode"] = "rgb_array"
    env = make_env(system, scenario, spec.action_level, **kwargs)
    u = env.unwrapped
    if policy is None:
        gains = u.scenario.controller_gains.get(controller)
        policy = ControllerPolicy(spec.build(u.nominal_config(), gains), env)
        policy.reset()
    rec = RunRecorder(
        angle_mask=u.angle_mask, rigid_load=u.truth.d == 6, coordinate_names=u.coordinate_names
    )
    obs, _ = env.reset(seed=seed)
    frame_every = max(1, int(round(1.0 / (30.0 * u.dt))))
    step = 0
    while True:
        action, _ = policy.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        rec.record(env, info)
        if frames is not None and step % frame_every == 0:
            frames.append(env.render())
        step += 1
        if terminated:
            rec.mark_crash(info["time"])
        if terminated or truncated:
            break
    env.close()
    name = u.scenario.name
    return EpisodeResult(system, label or controller, name, seed, rec.metrics(), rec)


def plan_runs(
    suite: dict[str, Any],
    systems: Sequence[str] | None,
    controllers: Sequence[str] | None,
    scenarios: Sequence[str] | None,
) -> list[tuple[str, str, str]]:
    """(system, controller, scenario) triples of the suite, filtered by the options."""
    plan = []
    for entry in suite["runs"]:
        system = entry["system"]
        if systems and system not in systems:
            continue
        for ctrl in entry["controllers"]:
            if controllers and ctrl not in controllers:
                continue
            for scen in entry["scenarios"]:
                if scenarios and scen not in scenarios:
                    continue
                plan.append((system, ctrl, scen))
    if scenarios:
        known = {s for _, _, s in plan}
        for scen in scenarios:
            if scen not in known:
                system = scen.partition("/")[0]
                ctrl = next(
                    (c for e in suite["runs"] if e["system"] == system for c in e["controllers"]
                     if not controllers or c in controllers), None,
                )
                if ctrl is None:
                    raise ValueError(f"no controller in the suite flies scenario {scen!r}")
                plan.append((system, ctrl, scen))
    return plan


def run_benchmark(
    out_dir: str | Path = "results",
    systems: Sequence[str] | None = None,
    controllers: Sequence[str] | None = None,
    scenarios: Sequence[str] | None = None,
    seeds: int | None = None,
    policy_path: str | None = None,
    video: bool = False,
    experiments: bool | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Run the suite and write results.json, results.csv, summary.md and plots.

    Args:
        out_dir: Output folder (created).
        systems: Systems to run (default: all in the suite).
        controllers: Controllers to run (default: all in the suite).
        scenarios: Scenarios to run; one not in the suite is run with its system's
            first controller.
        seeds: Seeds per (controller, scenario); ``None`` for the suite's.
        policy_path: A stable-baselines3 model to evaluate instead of the baselines, on
            the same scenarios (its action level must match the controller named).
        video: Also write a short video of the first seed of each scenario.
        experiments: Run the suite's experiments (dynamic limit, wrench limit);
            ``None`` runs them only when no filter is given.
        progress: Show a progress bar.
    """
    from multilift.evaluation import experiments as exp
    from multilift.evaluation import plots

    suite = default_suite()
    n_seeds = int(seeds if seeds is not None else suite.get("seeds", 1))
    if n_seeds < 1:
        raise ValueError(f"seeds={n_seeds} must be >= 1")
    plan = plan_runs(suite, systems, controllers, scenarios)
    policy = None
    if policy_path is not None:
        from multilift.evaluation.policies import load_sb3_policy

        policy = load_sb3_policy(policy_path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results: list[EpisodeResult] = []
    videos: list[Path] = []
    jobs = [(s, c, sc, seed) for (s, c, sc) in plan for seed in range(n_seeds)]
    for system, ctrl, scen, seed in tqdm(jobs, desc="bench", disable=not progress):
        frames: list[np.ndarray] | None = [] if video and seed == 0 else None
        label = None if policy_path is None else f"policy:{Path(policy_path).name}"
        res = run_episode(system, ctrl, scen, seed, policy=policy, frames=frames, label=label)
        results.append(res)
        if frames:
            videos.append(plots.write_video(frames, out / "videos", res))
    run_experiments = experiments if experiments is not None else not (
        systems or controllers or scenarios
    )
    exp_results = (
        exp.run_experiments(suite.get("experiments", []), systems, progress)
        if run_experiments else {}
    )
    doc = {
        "schema": 1,
        "runs": [r.row() for r in results],
        "experiments": exp_results,
        "config": {"suite": suite, "seeds": n_seeds, "policy": policy_path},
        "versions": package_versions(),
        "git": git_revision(),
    }
    (out / "results.json").write_text(json.dumps(doc, indent=2, default=_json_default))
    _write_csv(out / "results.csv", results)
    summary = summary_markdown(results, exp_results)
    (out / "summary.md").write_text(summary)
    plots.plot_runs(results, out / "plots")
    if exp_results:
        plots.plot_experiments(exp_results, out / "plots")
    return doc


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"cannot serialise {type(obj)}")


def _write_csv(path: Path, results: list[EpisodeResult]) -> None:
    if not results:
        path.write_text("")
        return
    keys = list(results[0].metrics)
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["system", "controller", "scenario", "seed", *keys])
        for r in results:
            writer.writerow([r.system, r.controller, r.scenario, r.seed,
                             *[r.metrics.get(k) for k in keys]])


def _mean_std(values: list[Any]) -> str:
    vals = [float(v) for v in values if v is not None]
    if not vals:
        return "-"
    arr = np.asarray(vals)
    if arr.size == 1:
        return f"{arr[0]:.4g}"
    return f"{arr.mean():.4g} ± {arr.std():.2g}"


def summary_markdown(results: list[EpisodeResult], experiments: dict[str, Any]) -> str:
    """Mean +- std of the main metrics per (controller, scenario), then experiments."""
    lines = ["# multilift benchmark", ""]
    groups: dict[tuple[str, str], list[EpisodeResult]] = {}
    for r in results:
        groups.setdefault((r.controller, r.scenario), []).append(r)
    header = ["controller", "scenario", "seeds", *SUMMARY_METRICS]
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for (ctrl, scen), runs in groups.items():
        cells = [ctrl, scen, str(len(runs))]
        for key in SUMMARY_METRICS:
            cells.append(_mean_std([r.metrics.get(key) for r in runs]))
        lines.append("| " + " | ".join(cells) + " |")
    from multilift.evaluation.experiments import experiments_markdown

    lines += ["", *experiments_markdown(experiments)]
    return "\n".join(lines) + "\n"
