"""The ``multilift`` command line: list, bench, wrench, tune, train, sweep, export."""

from __future__ import annotations

import argparse
import json
import os
import shlex
import signal
import sys
from collections.abc import Sequence
from typing import Any

from multilift.configs.suites import DEFAULT_SUITE, SUITES, load_suite, suite_size


def _cmd_list(args: argparse.Namespace) -> int:
    from multilift.controllers.registry import CONTROLLERS
    from multilift.envs.core.scenario import load_scenario, scenario_names
    from multilift.envs.core.system_spec import SYSTEM_SPECS

    print("Systems (Gymnasium ids):")
    for gym_id in (s.gym_id for s in SYSTEM_SPECS.values()):
        print(f"  {gym_id}")
    print("Controllers:")
    width = max(len(name) for name in CONTROLLERS)
    for spec in CONTROLLERS.values():
        print(f"  {spec.name:{width}s}  {spec.system:9s} {spec.action_level:14s} "
              f"{spec.description}")
    print("Scenarios:")
    from multilift.configs.formation_schema import load_formation_config

    names = {system: scenario_names(system) for system in SYSTEM_SPECS}
    width = max(len(name) for system_names in names.values() for name in system_names)
    for system, system_names in names.items():
        for name in system_names:
            description = (load_formation_config(scenario=name).description
                           if SYSTEM_SPECS[system].scenarios_are_configs
                           else load_scenario(name, system).description)
            print(f"  {name:{width}s}  {description}")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from multilift.evaluation.policies import PolicySource
    from multilift.evaluation.runner import run_benchmark

    seeds = None if args.seeds is None else (args.seeds[0] if len(args.seeds) == 1
                                              else args.seeds)
    if args.policy is None:
        given = [f for f, v in (("--checkpoint", args.checkpoint), ("--env-id", args.env_id),
                                ("--env-kwargs", args.env_kwargs)) if v is not None]
        if given:
            raise ValueError(f"{', '.join(given)} choose what --policy flies: give --policy")
        policy = None
    else:
        policy = PolicySource(args.policy, args.checkpoint, args.env_id, args.env_kwargs)
    doc = run_benchmark(
        out_dir=args.out, systems=args.systems, controllers=args.controllers,
        scenarios=args.scenarios, seeds=seeds, policy_path=policy,
        video=args.video, experiments=False if args.no_experiments else None,
        resume=args.resume, ray_address=args.ray, suite=args.suite,
        workers=1 if args.ray is not None else args.workers, fidelity=args.fidelity,
        experiment_names=args.experiments,
    )
    from pathlib import Path

    print((Path(args.out) / "summary.md").read_text())
    if policy is not None:
        flown = doc["config"]["policy_record"]
        steps = flown["trained_timesteps"]
        print(f"policy flown: {flown['model_file']} ("
              f"{'unknown' if steps is None else steps} training steps)")
    print(f"{len(doc['runs'])} runs written to {args.out}/ (results.json, results.csv, "
          "summary.md, plots/)")
    return 0


def _cmd_wrench(args: argparse.Namespace) -> int:
    from multilift.evaluation.plots.wrench import plot_wrench
    from multilift.evaluation.text_reports import format_wrench_report
    from multilift.evaluation.wrench_report import wrench_report

    if args.plot:
        from multilift.evaluation.results_io import writable_folder

        writable_folder(args.out, "--out")
    report = wrench_report(args.system, mass=args.mass)
    if args.plot:
        report["plots"] = [str(p) for p in plot_wrench(report, args.out)]
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(format_wrench_report(report))
    return 0


def _cmd_tune(args: argparse.Namespace) -> int:
    from multilift.evaluation.text_reports import format_tune_report
    from multilift.evaluation.tune_report import tune_report

    report = tune_report(delta2=args.delta2, iota2=args.iota2, rho2=args.rho2, k_r=args.k_r)
    print(json.dumps(report, indent=2) if args.json else format_tune_report(report))
    return 0


def _cmd_train(args: argparse.Namespace) -> int:
    options = _train_options(args)
    if args.backend == "rllib":
        if args.multi_agent:
            raise ValueError("--multi-agent is the stable-baselines3 path's flag; "
                             "--backend rllib always trains the multi_agent block")
        from multilift.training.rllib import train_rllib

        path = train_rllib(args.config, resume=args.resume, address=args.ray,
                           options=options)
    else:
        if args.ray is not None:
            raise ValueError("--ray needs --backend rllib (stable-baselines3 trains here)")
        from multilift.training.sb3 import train_from_config

        path = train_from_config(args.config, resume=args.resume, multi_agent=args.multi_agent,
                                 options=options)
    print(f"model saved to {path}")
    return 0


def _train_options(args: argparse.Namespace) -> Any:
    from multilift.training.run_record import RunOptions

    return RunOptions(out=args.out, seed=args.seed, total_timesteps=args.total_timesteps,
                      into_policies=args.into_policies)


def _resume_command(args: argparse.Namespace, run_dir: Any) -> str:
    """The ``multilift train`` command that continues an interrupted run."""
    words = ["multilift", "train", args.config]
    if args.multi_agent:
        words.append("--multi-agent")
    words += ["--into-policies"] if args.into_policies else ["--out", str(run_dir)]
    for flag, value in (("--seed", args.seed), ("--total-timesteps", args.total_timesteps)):
        if value is not None:
            words += [flag, str(value)]
    return shlex.join([*words, "--resume"])


def _interrupted_training(args: argparse.Namespace, err: Any) -> None:
    """Say where an interrupted training run is, what it kept and how to go on."""
    if err.checkpoint is None:
        print(f"multilift: interrupted at {err.steps} steps before any checkpoint; the run "
              f"folder is {err.run_dir}", file=sys.stderr)
    else:
        print(f"multilift: interrupted at {err.steps} steps; checkpoint kept: "
              f"{err.checkpoint} (bench it: multilift bench --policy {err.run_dir})",
              file=sys.stderr)
    print(f"multilift: continue with: {_resume_command(args, err.run_dir)}", file=sys.stderr)


def _cmd_sweep(args: argparse.Namespace) -> int:
    from multilift.training.sweep import run_sweep

    rows = run_sweep(args.config, address=args.ray, resume=args.resume)
    for r in rows:
        print(f"{r['metrics']}  {r['changes']}  {r['run']}")
    print(f"{len(rows)} trials, best first, in sweep.json and sweep.csv")
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    try:
        from multilift.evaluation.export import export_onnx
    except ImportError as err:
        raise RuntimeError(f"multilift export needs torch and stable-baselines3 ({err.name} "
                           "is missing): pip install multilift[export]") from None

    done = export_onnx(args.run, args.onnx)
    meta = done.metadata
    print(f"wrote {done.path}: {meta['multilift.about']}")
    print(f"  env: {meta['multilift.env_id']} {meta['multilift.env_kwargs']}")
    if "multilift.baseline" in meta:
        print(f"  needs the baseline: {meta['multilift.baseline']}")
    return 0


def _mass_kg(text: str) -> float:
    """``--mass``: a finite load mass in kg, > 0 and plausible (argparse type)."""
    from multilift.configs.schema import LOAD_MASS_MAX_KG

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of kg") from None
    if not (0.0 < value <= LOAD_MASS_MAX_KG):  # also refuses nan and inf
        raise argparse.ArgumentTypeError(
            f"{text!r} must be a finite mass in kg, > 0 and <= {LOAD_MASS_MAX_KG:g}")
    return value


def _int_at_least(text: str, least: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < least:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= {least}")
    return value


def _non_negative_int(text: str) -> int:
    """An integer >= 0 (argparse type)."""
    return _int_at_least(text, 0)


def _positive_int(text: str) -> int:
    """An integer >= 1 (argparse type)."""
    return _int_at_least(text, 1)


def _cores() -> int:
    """The CPU cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _count(text: str) -> int:
    """``--workers``: a whole number >= 1 (argparse type)."""
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be a whole number >= 1")
    return int(text)


def _bench_description() -> str:
    """``bench --help``'s description: each shipped suite, its seeds and size."""
    lines = ["Fly the baselines of a shipped suite over its seeds and write results.json, "
             "results.csv, summary.md (errors in mm and deg, why a run failed) and plots/ "
             "into --out. Suites:"]
    for name, file in SUITES.items():
        suite = load_suite(name)
        default = ", the default" if name == DEFAULT_SUITE else ""
        experiments = ", ".join(
            e if isinstance(e, str) else f"{e['name']} at {', '.join(map(str, e['values']))}"
            for e in suite.get("experiments", [])) or "none"
        lines.append(f"{name} (configs/{file}.yaml{default}): {suite_size(suite)} runs, "
                     f"seeds 0..{int(suite['seeds']) - 1}, experiments: {experiments}.")
    return " ".join(lines)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``multilift``."""
    parser = argparse.ArgumentParser(
        prog="multilift", description="Quadrotor teams carrying one load: envs and baselines."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("list", help="systems, controllers and scenarios")
    p.set_defaults(func=_cmd_list)

    p = sub.add_parser("bench", help="run controllers x scenarios x seeds (the main job)",
                       description=_bench_description())
    p.add_argument("--suite", default=DEFAULT_SUITE, metavar="NAME",
                   help=f"the suite to run: {' or '.join(SUITES)} (default: {DEFAULT_SUITE}; "
                        "see above)")
    p.add_argument("--systems", nargs="+",
                   help="systems to run (default: all in the suite)")
    p.add_argument("--controllers", nargs="+",
                   help="controllers to run (default: all in the suite)")
    p.add_argument("--scenarios", nargs="+",
                   help="scenarios (system/name) to run (default: all in the suite); one "
                        "not in the suite is flown by the suite's controllers of its system")
    p.add_argument("--seeds", type=int, nargs="+", metavar="N",
                   help="a count of seeds (0..N-1), or an explicit list: --seeds 7 8 9 "
                        "(default: the suite's count, see above)")
    p.add_argument("--out", default="results", help="output folder (default: results)")
    p.add_argument("--policy", metavar="PATH",
                   help="a trained run (folder: its final model, else its newest checkpoint; "
                        "or a model or checkpoint file in it): flies its env and scenarios "
                        "beside the baselines; or, with --env-id, any stable-baselines3 "
                        "model.zip")
    p.add_argument("--checkpoint", type=int, metavar="N",
                   help="with --policy RUN: fly the run's checkpoint after N training steps")
    p.add_argument("--env-id", metavar="ID",
                   help="with --policy model.zip trained outside `multilift train` (no "
                        "run.json): the Gymnasium id to fly it on, e.g. multilift/ACTS-v1")
    p.add_argument("--env-kwargs", metavar="JSON",
                   help="with --env-id: the env arguments as a JSON object, e.g. "
                        """'{"scenario": "acts/hover", "action_level": "velocity"}'""")
    p.add_argument("--fidelity", metavar="F",
                   help="fly the baselines and the policy on this backend: rigid_body, "
                        "ideal_thrust or analytic (default: each env's own; a policy's, "
                        "the one it was trained on); every row records the fidelity flown")
    p.add_argument("--video", action="store_true",
                   help="also write a video of the first seed of each scenario")
    p.add_argument("--no-experiments", action="store_true",
                   help="skip the limit experiments (dynamic limit, wrench limit; they run "
                        "by default when no --systems, --controllers, --scenarios, --fidelity "
                        "or --policy filter is given)")
    p.add_argument("--experiments", nargs="+", metavar="NAME",
                   help="run only these limit experiments (acts/dynamic-limit, "
                        "acts/wrench-limit), flown by the ACTS --controllers (default "
                        "backstepping) and the --policy; with --scenarios, those runs too")
    p.add_argument("--resume", action="store_true",
                   help="reuse the runs an interrupted bench in --out finished (runs.jsonl) "
                        "and fly only the others")
    p.add_argument("--workers", type=_count, default=_cores(), metavar="N",
                   help="local processes flying the runs and experiment rows, with the same "
                        "numbers as one (default: this machine's cores, %(default)s here)")
    p.add_argument("--ray", nargs="?", const="local", metavar="ADDRESS",
                   help="fly the runs as Ray tasks: on a local Ray instance, or on the "
                        "cluster at ADDRESS (auto, HOST:PORT, ray://HOST:PORT); needs "
                        "multilift[distributed]")
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("wrench", help="capacity margin over a configuration sweep")
    p.add_argument("system", choices=["acts"], help="the system")
    p.add_argument("--mass", type=_mass_kg, required=True, help="load mass (kg)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("--plot", action="store_true", help="draw tension space, wrench set, gamma")
    p.add_argument("--out", default="results/wrench",
                   help="folder for --plot (default: %(default)s)")
    p.set_defaults(func=_cmd_wrench)

    p = sub.add_parser("tune", help="Fly-Crane H-infinity gain (Theorem 1)")
    p.add_argument("--delta2", type=float, default=0.055,
                   help="bound (12) on ||dJ^T dJ|| (default: %(default)s)")
    p.add_argument("--iota2", type=float, default=0.078,
                   help="bound (13) on lambda_min(J^T J) (default: %(default)s)")
    p.add_argument("--rho2", type=float, default=0.01,
                   help="bound (14) on ||Jdot^T Jdot|| (default: %(default)s)")
    p.add_argument("--k-r", dest="k_r", type=float, default=15.0,
                   help="velocity gain k_R (default: %(default)s)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_cmd_tune)

    p = sub.add_parser("train", help="train a policy from a YAML config (stable-baselines3 "
                                      "or RLlib)")
    p.add_argument("config", help="training config (YAML), e.g. configs/train/acts_hover.yaml")
    p.add_argument("--backend", choices=["sb3", "rllib"], default="sb3",
                   help="sb3: stable-baselines3 here (default); rllib: RLlib PPO on the "
                        "multi-agent env, on Ray (needs multilift[distributed])")
    p.add_argument("--ray", metavar="ADDRESS",
                   help="with --backend rllib: the Ray cluster to run on (auto, HOST:PORT, "
                        "ray://HOST:PORT); default: a local Ray instance")
    p.add_argument("--out", metavar="DIR",
                   help="the run folder (default: the config's out_dir, else a fresh "
                        "runs/<config name>-<time>/); one that holds a run is refused "
                        "without --resume")
    p.add_argument("--seed", type=_non_negative_int, metavar="N",
                   help="override the config's seed (recorded in run.json)")
    p.add_argument("--total-timesteps", type=_positive_int, metavar="N",
                   help="override the config's total_timesteps (recorded in run.json)")
    p.add_argument("--into-policies", action="store_true",
                   help="maintainers only: write into the config's policy_dir, the committed "
                        "run under training/policies/ (empty it first)")
    p.add_argument("--experiments", nargs="+", metavar="NAME",
                   help="run only these limit experiments (acts/dynamic-limit, "
                        "acts/wrench-limit), flown by the ACTS --controllers (default "
                        "backstepping) and the --policy; with --scenarios, those runs too")
    p.add_argument("--resume", action="store_true",
                   help="continue the run in --out (or the config's folder) from its last "
                        "checkpoint")
    p.add_argument("--multi-agent", action="store_true",
                   help="train the config's multi_agent block: one policy shared by the "
                        "quadrotors, each on its own local observation")
    p.set_defaults(func=_cmd_train)

    p = sub.add_parser("sweep", help="a grid of training runs (hyperparameters, domain "
                                      "randomisation) on Ray Tune")
    p.add_argument("config", help="sweep config (YAML), e.g. configs/sweeps/acts_hover_dr.yaml")
    p.add_argument("--ray", metavar="ADDRESS",
                   help="the Ray cluster to run on (auto, HOST:PORT, ray://HOST:PORT); "
                        "default: a local Ray instance")
    p.add_argument("--experiments", nargs="+", metavar="NAME",
                   help="run only these limit experiments (acts/dynamic-limit, "
                        "acts/wrench-limit), flown by the ACTS --controllers (default "
                        "backstepping) and the --policy; with --scenarios, those runs too")
    p.add_argument("--resume", action="store_true",
                   help="restore the interrupted sweep in its out_dir")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("export", help="write a trained policy as ONNX (needs "
                                       "multilift[export])",
                       description="Write the deterministic policy of a stable-baselines3 "
                                   "run (observation -> normalised action, with the clipping "
                                   "of predict) as ONNX, with its env, and for a residual "
                                   "run its baseline, in the file's metadata. A multi-agent "
                                   "run exports its per-agent policy.")
    p.add_argument("run", help="a run folder (e.g. training/policies/acts-hover-ppo), or a "
                               "model or checkpoint file in one")
    p.add_argument("--onnx", required=True, metavar="FILE", help="the ONNX file to write")
    p.set_defaults(func=_cmd_export)
    return parser


#: Set when Ctrl-C arrives: numba turns one that lands while it compiles into an error of
#: its own ("no compiled object yet"), which is then reported as the interruption it was.
_SIGINT_SEEN = [False]


def _note_sigint(signum: int, frame: Any) -> None:
    _SIGINT_SEEN[0] = True
    signal.default_int_handler(signum, frame)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``multilift`` command."""
    args = build_parser().parse_args(argv)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _note_sigint)
    try:
        return int(args.func(args))
    except (ValueError, TypeError, RuntimeError, OSError) as err:
        if _SIGINT_SEEN[0]:
            print("multilift: interrupted (numba was compiling the kernels; the next run "
                  "compiles them again)", file=sys.stderr)
            return 130
        message = " ".join(str(err).split())  # one line, whatever the error's layout
        print(f"multilift: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as err:
        from multilift.training.run_record import TrainingInterrupted

        if isinstance(err, TrainingInterrupted):
            _interrupted_training(args, err)
        else:
            print("multilift: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
