"""Benchmark runner: controllers x scenarios x seeds, with results table and plots.

``run_benchmark`` is the project's main job (``multilift bench``). It writes into the
output folder:

- ``results.json``: ``{"schema": 1, "runs": [{"system", "controller", "scenario",
  "seed", "env_id", "fidelity", "action_level", "control_rate_hz", "metrics"}],
  "experiments": {...}, "config": ..., "versions": ..., "git": ...}``: each run says how
  it was flown, read from its env (the id with its version, ``multilift/ACTS-v1``);
- ``results.csv``: one row per run, the same columns before the metrics;
- ``summary.md``: a table per system of mean +- std per controller and scenario, in mm
  and deg, with why runs failed (:mod:`multilift.evaluation.summary`), and the
  experiments' tables;
- ``plots/``: tracking of the load and of the cable coordinates, error histograms;
- ``videos/`` with ``video=True``;
- ``runs.jsonl`` and ``runs/``: the journal of finished runs, one line per run appended
  (and fsynced) when the run has finished, with its time series in ``runs/<key>.pkl``
  written first. ``resume=True`` (``multilift bench --resume``) reuses the runs it names,
  keyed by (system, controller, scenario, seed, the fidelity asked for), and flies only
  the others; a line that is cut off or whose time series is missing counts as not
  finished.

``fidelity`` (``multilift bench --fidelity``) flies the baselines and the policy on
another backend than their own (a policy trained on ``analytic`` on ``rigid_body``);
a system, action level or scenario that the backend does not model is refused before
anything flies.

``ray_address`` (``multilift bench --ray [ADDRESS]``) flies the runs as Ray tasks
(:mod:`multilift.evaluation.ray_bench`), on a local instance or a cluster; the files and
their numbers are the same, and the journal is written as each task finishes.

Each output file is written to a temporary file and renamed over the old one, only after
every run has finished: a bench that fails, is interrupted or selects nothing leaves the
previous results as they were.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Generator, Sequence
from contextlib import closing
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from multilift.configs.suites import DEFAULT_SUITE, load_suite
from multilift.controllers.registry import get_controller_spec
from multilift.envs.core.scenario import scenario_system
from multilift.evaluation.episodes import (
    Job,
    diagnostics,
    fly_job,
)
from multilift.evaluation.kernel_warmup import WarmSpec, warm_kernels
from multilift.evaluation.policies import (
    SYSTEM_IDS,
    PolicyRun,
    PolicySource,
)
from multilift.evaluation.provenance import git_revision, package_versions
from multilift.evaluation.results_io import (
    EpisodeResult,
    RunJournal,
    atomic_write,
    json_default,
    run_key,
    writable_folder,
    write_csv,
)
from multilift.evaluation.summary import summary_markdown


def _warm_specs(jobs: Sequence[Job]) -> list[WarmSpec]:
    """What :func:`warm_kernels` needs for the first baseline run of each system in ``jobs``."""
    specs: dict[str, WarmSpec] = {}
    for system, ctrl, scen, _, fidelity in jobs:
        if ctrl is not None and system not in specs:
            kwargs = diagnostics(system, fidelity)
            if fidelity is not None:
                kwargs["fidelity"] = fidelity
            specs[system] = (system, SYSTEM_IDS[system], get_controller_spec(ctrl).action_level,
                             scen, kwargs)
    return list(specs.values())


def check_fidelity(jobs: Sequence[Job], run: PolicyRun | None, fidelity: str | None) -> None:
    """Refuse ``--fidelity`` for any planned run whose env does not model it.

    Each distinct env of ``jobs`` (system, action level, scenario) is built once at
    ``fidelity`` and closed, so that a refusal comes before anything flies.

    Raises:
        ValueError: naming ``--fidelity``, the allowed values, and the env that refuses
            it with the env's own reason.
    """
    if fidelity is None:
        return
    from multilift.envs.core.step_kernel import FIDELITIES
    from multilift.evaluation.episodes import make_env

    if fidelity not in FIDELITIES:
        raise ValueError(f"--fidelity {fidelity!r}: must be one of {', '.join(FIDELITIES)}")
    seen: set[tuple[str, str, str]] = set()
    for system, ctrl, scen, _, _ in jobs:
        level = "policy" if ctrl is None else get_controller_spec(ctrl).action_level
        key = (system, level, json.dumps(scen, sort_keys=True))
        if key in seen:
            continue
        seen.add(key)
        try:
            if ctrl is None:
                assert run is not None  # a policy job comes with its run
                env = run.make_env(scen, fidelity=fidelity, **diagnostics(system, fidelity))
            else:
                env = make_env(system, scen, level, fidelity=fidelity,
                               **diagnostics(system, fidelity))
        except (TypeError, ValueError) as err:
            who = run.name if ctrl is None and run is not None else ctrl
            raise ValueError(f"--fidelity {fidelity}: {who} on {system} ({scen}) cannot fly "
                             f"it: {err}") from None
        env.close()


def _fly_pending(jobs: Sequence[Job], pending: Sequence[int], videos: Sequence[bool],
                 run: PolicyRun | None, source: PolicySource | None,
                 ray_address: str | None, workers: int, progress: bool,
                 ) -> Generator[tuple[int, EpisodeResult, list[np.ndarray] | None], None, None]:
    """The runs ``pending`` (indices of ``jobs``) as they finish: here, in workers or on Ray.

    Here and in workers, the kernels are warmed first and the systems flown in turn, so
    that the progress bar's mean rate (and ETA) is a fair mix from the first runs on; the
    results keep the plan's order (their index).
    """
    # Workers load the policy themselves, from its absolute path.
    absolute = None if source is None else replace(source, path=str(Path(source.path).resolve()))
    if ray_address is not None:
        from multilift.evaluation.ray_bench import ray_runs

        return ray_runs([(jobs[i], videos[i]) for i in pending], absolute, ray_address,
                        indices=pending)
    specs = _warm_specs([jobs[i] for i in pending])
    warm_kernels(specs, sys.stderr if progress else None)
    order = interleave_systems(pending, [job[0] for job in jobs])
    if workers > 1 and len(order) > 1:
        from multilift.evaluation.process_pool import start_pool

        pool = start_pool(min(workers, len(order)), specs)  # ready before the bar starts
        return _pool_runs([(jobs[i], videos[i]) for i in order], order, absolute, pool)
    return ((i, *fly_job(jobs[i], run, videos[i])) for i in order)


def _pool_runs(jobs: Sequence[tuple[Job, bool]], indices: Sequence[int],
               source: PolicySource | None, pool: Any,
               ) -> Generator[tuple[int, EpisodeResult, list[np.ndarray] | None], None, None]:
    """Fly ``(job, video)`` pairs in ``pool``'s workers; yield ``(index, result, frames)``."""
    from multilift.evaluation.process_pool import pool_imap
    from multilift.evaluation.ray_bench import fly_task

    calls = [(fly_task, (job, source, video)) for job, video in jobs]
    with closing(pool_imap(calls, len(calls), pool)) as finished:
        for k, (result, frames) in finished:
            yield indices[k], result, frames


def interleave_systems(indices: Sequence[int], systems: Sequence[str]) -> list[int]:
    """``indices`` reordered to take the systems in turn (each system's own order kept).

    Args:
        indices: Positions of the jobs to fly.
        systems: The system of every job (indexed by position).
    """
    queues: dict[str, list[int]] = {}
    for i in indices:
        queues.setdefault(systems[i], []).append(i)
    order: list[int] = []
    for rank in range(max((len(q) for q in queues.values()), default=0)):
        order += [q[rank] for q in queues.values() if rank < len(q)]
    return order


def _check_names(suite: dict[str, Any], systems: Sequence[str] | None,
                 controllers: Sequence[str] | None, scenarios: Sequence[str] | None) -> None:
    """Refuse unknown system, controller and scenario names, listing the known ones."""
    from multilift.controllers.registry import CONTROLLERS
    from multilift.envs.core.scenario import scenario_names

    for name in systems or ():
        if name not in SYSTEM_IDS:
            raise ValueError(f"unknown system {name!r}; known: {', '.join(SYSTEM_IDS)}")
    for name in controllers or ():
        if name not in CONTROLLERS:
            raise ValueError(f"unknown controller {name!r}; known: {', '.join(CONTROLLERS)}")
    for name in scenarios or ():
        system = scenario_system(name)
        known = scenario_names(system) if system in SYSTEM_IDS else []
        if name not in known:
            every = [s for sys_name in SYSTEM_IDS for s in scenario_names(sys_name)]
            raise ValueError(f"unknown scenario {name!r}; known: {', '.join(every)}")
        if systems and system not in systems:
            raise ValueError(f"scenario {name!r} is a scenario of {system}, which --systems "
                             f"({', '.join(systems)}) leaves out")


def _dict_scenario_name(scenario: dict[str, Any]) -> str:
    """A scenario dict's name: its own, else ``system/custom`` of its ``base``."""
    if scenario.get("name"):
        return str(scenario["name"])
    base = str(scenario.get("base", ""))
    return f"{base.partition('/')[0]}/custom" if base else ""


def plan_runs(
    suite: dict[str, Any],
    systems: Sequence[str] | None,
    controllers: Sequence[str] | None,
    scenarios: Sequence[str | dict[str, Any]] | None,
) -> list[tuple[str, str, str | dict[str, Any]]]:
    """(system, controller, scenario) triples of the suite, filtered by the options.

    A scenario not in the suite (a name or a dict ``{"name": "system/...", ...}``, or
    ``{"base": "system/...", ...}``) is run by every suite controller of its system, or,
    if ``controllers`` are given, by those of them that fly its system (a registered
    baseline the suite does not list included).
    """
    plan: list[tuple[str, str, str | dict[str, Any]]] = []
    names = [s if isinstance(s, str) else _dict_scenario_name(s) for s in scenarios or ()]
    for entry in suite["runs"]:
        system = entry["system"]
        if systems and system not in systems:
            continue
        for ctrl in entry["controllers"]:
            if controllers and ctrl not in controllers:
                continue
            for scen in entry["scenarios"]:
                if scenarios and scen not in names:
                    continue
                plan.append((system, ctrl, scen))
    known = {s for _, _, s in plan if isinstance(s, str)}
    for scen, name in zip(scenarios or (), names, strict=True):
        if isinstance(scen, str) and scen in known:
            continue
        system = scenario_system(name)
        ctrls = ([c for c in controllers if get_controller_spec(c).system == system]
                 if controllers else
                 [c for e in suite["runs"] if e["system"] == system for c in e["controllers"]])
        if not ctrls:
            raise ValueError(f"no controller flies scenario {name!r}: neither the suite nor "
                             "--controllers has one of its system")
        plan += [(system, c, scen) for c in dict.fromkeys(ctrls)]
    return plan


def _seed_list(seeds: int | Sequence[int] | None, default: int) -> list[int]:
    """A seed count (0..n-1) or an explicit list of seeds."""
    if seeds is None:
        seeds = default
    if isinstance(seeds, bool):
        raise ValueError(f"--seeds {seeds!r}: give a count or distinct seeds >= 0")
    if isinstance(seeds, int):
        if seeds < 1:
            raise ValueError(f"--seeds {seeds}: a count must be >= 1")
        return list(range(seeds))
    out = [int(s) for s in seeds]
    if not out or any(s < 0 for s in out) or len(set(out)) != len(out):
        raise ValueError(f"--seeds {out}: give a count or distinct seeds >= 0")
    return out


def run_benchmark(
    out_dir: str | Path = "results",
    systems: Sequence[str] | None = None,
    controllers: Sequence[str] | None = None,
    scenarios: Sequence[str] | None = None,
    seeds: int | Sequence[int] | None = None,
    policy_path: str | PolicySource | None = None,
    video: bool = False,
    experiments: bool | None = None,
    progress: bool = True,
    resume: bool = False,
    ray_address: str | None = None,
    suite: str = DEFAULT_SUITE,
    workers: int = 1,
    fidelity: str | None = None,
    experiment_names: Sequence[str] | None = None,
) -> dict[str, Any]:
    """Run the suite and write results.json, results.csv, summary.md and plots.

    Args:
        out_dir: Output folder (created).
        systems: Systems to run (default: all in the suite).
        controllers: Controllers to run (default: all in the suite).
        scenarios: Scenarios to run; one not in the suite is run with its system's
            controllers.
        seeds: A count of seeds (0..n-1) or an explicit list; ``None`` for the suite's.
        policy_path: A trained policy (run folder, its ``model.zip`` or a checkpoint; or a
            :class:`~multilift.evaluation.policies.PolicySource` with ``--checkpoint``
            or ``--env-id``): its env is rebuilt from the run record and it flies the
            scenarios it was trained on (or ``scenarios``), beside the baselines of its
            system on the same seeds. ``results.json`` names the model file flown and
            its training steps (``config.policy_record``).
        video: Also write a short video of the first seed of each scenario.
        experiments: Run the suite's experiments (dynamic limit, wrench limit);
            ``None`` runs them only when no filter or policy is given.
        progress: Show a progress bar.
        resume: Reuse the runs that ``runs.jsonl`` in ``out_dir`` says finished (an
            interrupted bench) and fly only the others; without it the journal starts
            afresh. Runs that record a video are flown again.
        ray_address: Fly the runs as Ray tasks (``multilift bench --ray``): ``"local"``
            starts a local Ray instance, anything else is a cluster address (``auto``,
            ``HOST:PORT``, ``ray://HOST:PORT``); ``None`` flies them here, one by one.
            Both write the same files with the same numbers; each row of the
            experiments is a Ray task too.
        suite: The shipped suite the runs and filters come from
            (:data:`~multilift.configs.suites.SUITES`):
            ``quick`` (the default) or ``full``.
        workers: Fly the runs and experiment rows in this many local processes
            (:mod:`multilift.evaluation.process_pool`; 1: here, one by one); the
            numbers are the same. Not with ``ray_address``.
        fidelity: Fly every run, baselines and policy, on this backend (``rigid_body``,
            ``ideal_thrust`` or ``analytic``; ``None``: each env's own, a policy's the
            one it was trained on). Each row records the fidelity it flew. A filter: the
            experiments, which reproduce the papers at ``rigid_body``, are not run.
        experiment_names: Run only these experiments (``multilift bench --experiments``;
            the suite's rows of each, or its whole ladder if the suite lacks it), flown
            by ``controllers`` of the experiment's system and the policy (default:
            ``backstepping``); no other runs unless ``scenarios`` are given.

    Raises:
        ValueError: for unknown names, a bad policy or an output folder that is a file or
            cannot be written, before anything runs or is written.
    """
    from multilift.evaluation import experiments as exp
    from multilift.evaluation import plots

    plan_suite = load_suite(suite)
    seed_list = _seed_list(seeds, int(plan_suite.get("seeds", 1)))
    _check_names(plan_suite, systems, controllers, scenarios)
    run = None
    plan_scenarios: Sequence[str | dict[str, Any]] | None = scenarios
    source = PolicySource(policy_path) if isinstance(policy_path, str) else policy_path
    if source is not None:
        run = source.load()
        if systems and run.system not in systems:
            raise ValueError(f"policy {run.name} was trained on {run.system}, not on "
                             f"{', '.join(systems)}")
        for name in scenarios or ():
            if scenario_system(name) != run.system:
                raise ValueError(f"policy {run.name} was trained on {run.system}; it cannot "
                                 f"fly scenario {name!r}")
        plan_scenarios = list(scenarios) if scenarios else [run.scenario]
        systems = [run.system]
    only_experiments = experiment_names is not None and not scenarios
    plan = [] if only_experiments else plan_runs(plan_suite, systems, controllers,
                                                 plan_scenarios)
    jobs: list[Job] = [
        (s, c, sc, seed, fidelity) for (s, c, sc) in plan for seed in seed_list]
    if run is not None and not only_experiments:
        jobs += [(run.system, None, sc, seed, fidelity) for sc in plan_scenarios or ()
                 for seed in seed_list]
    run_experiments = experiments if experiments is not None else (
        experiment_names is not None or not (systems or controllers or scenarios or run
                                             or fidelity))
    if run_experiments and fidelity is not None:
        raise ValueError(f"--fidelity {fidelity} flies the runs; the experiments reproduce "
                         "the papers at rigid_body: run them without --fidelity")
    check_fidelity(jobs, run, fidelity)
    exp_entries, flyers = _experiment_plan(plan_suite, experiment_names, controllers, source,
                                           None if run is None else run.system)
    if not jobs and not run_experiments:
        raise ValueError("nothing to run: the filters select no (controller, scenario) pair")
    if run_experiments:  # refuse a bad experiment entry before anything runs
        for entry in exp_entries:
            exp.experiment_rows(entry)
    if workers < 1 or (workers > 1 and ray_address is not None):
        raise ValueError(f"--workers {workers}: give a count >= 1, and none with --ray "
                         "(Ray places the runs itself)")
    if ray_address is not None:  # before the output folder is touched
        from multilift.evaluation.ray_session import import_ray

        import_ray()
    out = writable_folder(out_dir, "--out")
    journal = RunJournal(out, resume=resume)
    name = run.name if run is not None else ""
    keys = [run_key(s, c if c is not None else name, sc, seed, f) for s, c, sc, seed, f in jobs]
    videos = [video and seed == seed_list[0] for _, _, _, seed, _ in jobs]
    # A journaled run is reused unless it must record a video.
    results: list[EpisodeResult | None] = [
        None if v else journal.finished.get(k) for k, v in zip(keys, videos, strict=True)]
    pending = [i for i, r in enumerate(results) if r is None]
    finished = _fly_pending(jobs, pending, videos, run, source, ray_address, workers,
                            progress)
    # closing: an interruption ends the runs in flight (and a Ray session) at once.
    with closing(finished), tqdm(total=len(jobs), initial=len(jobs) - len(pending),
                                 desc="bench", unit="run", smoothing=0.0,
                                 disable=not progress) as bar:
        for i, res, frames in finished:
            journal.add(keys[i], res)
            results[i] = res
            if frames:
                plots.write_video(frames, out / "videos", res)
            bar.update()
    done = [r for r in results if r is not None]
    assert len(done) == len(jobs)
    exp_results = (
        exp.run_experiments(exp_entries, systems, progress, ray_address, workers, flyers)
        if run_experiments else {}
    )
    doc = {
        "schema": 1,
        "runs": [r.row() for r in done],
        "experiments": exp_results,
        "config": {"suite_name": suite, "suite": plan_suite, "seeds": seed_list,
                   "fidelity": fidelity,
                   "policy": None if source is None else source.path,
                   "policy_record": None if run is None else _policy_record(run)},
        "versions": package_versions(),
        "git": git_revision(),
    }
    atomic_write(out / "results.json", json.dumps(doc, indent=2, default=json_default))
    write_csv(out / "results.csv", done)
    atomic_write(out / "summary.md", summary_markdown(done, exp_results))
    plots.plot_runs(done, out / "plots")
    if exp_results:
        plots.plot_experiments(exp_results, out / "plots")
    return doc


def _experiment_plan(suite: dict[str, Any], names: Sequence[str] | None,
                     controllers: Sequence[str] | None, source: PolicySource | None,
                     policy_system: str | None = None) -> tuple[list[Any], list[Any]]:
    """The experiment entries to run and who flies them (names, then the policy).

    Without ``names``: the suite's experiments, flown by ``backstepping`` alone (the
    bench's default). With them: those experiments (the suite's entry of each, else its
    whole ladder), flown by the ACTS ``controllers`` (default ``backstepping``) and the
    policy.

    Raises:
        ValueError: for an unknown experiment, controllers none of which flies the ACTS,
            or a policy (of ``policy_system``) not trained on it.
    """
    from multilift.evaluation.experiments import EXPERIMENTS

    if names is None:
        return list(suite.get("experiments", [])), ["backstepping"]
    entries: list[Any] = []
    for name in names:
        if name not in EXPERIMENTS:
            raise ValueError(f"--experiments {name!r} unknown; known: {', '.join(EXPERIMENTS)}")
        entries.append(next((e for e in suite.get("experiments", [])
                             if (e if isinstance(e, str) else e.get("name")) == name), name))
    flyers: list[Any] = [c for c in controllers or ()
                         if get_controller_spec(c).system == "acts"]
    if controllers and not flyers:
        raise ValueError(f"--experiments: none of --controllers {', '.join(controllers)} "
                         "flies the ACTS (the limit experiments' system)")
    if not controllers:
        flyers = ["backstepping"]
    if source is not None:
        if policy_system != "acts":
            raise ValueError(f"--experiments: the policy was trained on {policy_system}; the "
                             "limit experiments fly the ACTS")
        flyers.append(replace(source, path=str(Path(source.path).resolve())))
    return entries, flyers


def _policy_record(run: PolicyRun) -> dict[str, Any]:
    """What ``results.json`` says of the policy flown: its env, model file and steps."""
    return {**{k: run.record.get(k) for k in ("env_id", "env_kwargs", "residual")},
            "model_file": run.model_file, "trained_timesteps": run.trained_timesteps,
            "status": run.record.get("status")}
