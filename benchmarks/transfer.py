"""Transfer: a policy trained on the analytic backend, flown on every backend.

    python benchmarks/transfer.py [RUN_DIR] [--seeds 100 101 ...] [--save DIR]

Reads the run (default ``training/policies/acts-hover-analytic-ppo``, trained by
``multilift train configs/train/acts_hover_analytic.yaml``: PPO on
``fidelity="analytic"``)
and flies it, unchanged, on the held-out seeds of its scenario through the benchmark's
episode loop (:func:`multilift.evaluation.episodes.fly_episode`) on ``analytic`` (what it
learned in) and MuJoCo ``rigid_body`` (rotors and the onboard attitude loop), beside the
backstepping baseline on ``rigid_body``. (Not on ``ideal_thrust``: its observation has no
thrust axes, so the policy's input does not fit it; analytic quadrotors report the attitude
of their thrust vector, as rigid bodies do.) Prints the learning curve and the table
(markdown) with the ratio of each RMS error to the analytic one (the issue's bound:
rigid_body at most 1.5x). ``--stochastic`` adds the policy with its exploration noise
on (actions sampled from its Gaussian, as in training; torch seeded per episode), on both
backends: what a policy explores in the analytic backend against what that exploration
does on MuJoCo.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from multilift.evaluation.episodes import fly_episode, run_episode
from multilift.evaluation.policies import load_policy_run
from multilift.training.sb3 import read_learning_curve

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402
from _tables import Tables  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_RUN = ROOT / "training" / "policies" / "acts-hover-analytic-ppo"
FIDELITIES = ("analytic", "rigid_body")


def _stats(metrics: list[dict]) -> tuple[float, float, float, int]:
    rms = np.array([m["rms_position_error_m"] for m in metrics]) * 1000
    return float(rms.mean()), float(rms.std()), float(rms.max()), sum(
        bool(m["crashed"]) for m in metrics)


class Exploring:
    """A run's SB3 model that samples its actions (exploration noise on), seeded."""

    def __init__(self, model: Any, seed: int) -> None:
        import torch

        self.model = model
        torch.manual_seed(seed)

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The sampled action, whatever ``deterministic`` asks."""
        return self.model.predict(obs, deterministic=False)


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", nargs="?", default=str(DEFAULT_RUN))
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(100, 110)))
    parser.add_argument("--stochastic", action="store_true",
                        help="also fly the policy with its exploration noise on")
    parser.add_argument("--save", metavar="DIR",
                        help="also write the tables as DIR/table.json (for the docs)")
    args = parser.parse_args(argv)
    run_dir = Path(args.run)
    record = json.loads((run_dir / "run.json").read_text())
    run = load_policy_run(run_dir)
    print(f"# {run_dir.name}: {record['trained_timesteps']:,} steps on "
          f"{run.env_kwargs.get('fidelity')}, {record['wall_time_s'] / 60:.1f} min; "
          f"{describe()}")
    tables = Tables(argv)
    tables.table(f"Learning curve of {run_dir.name} (its eval.csv)",
                 ["steps", "wall (min)", "RMS load error (mm)", "worst seed (mm)"])
    for r in read_learning_curve(run_dir):
        tables.row(f"{r['timesteps']:,.0f}", f"{r['wall_time_s'] / 60:.1f}",
                   f"{r['rms_position_error_m'] * 1000:.1f}",
                   f"{r['max_rms_position_error_m'] * 1000:.1f}")
    start = time.perf_counter()
    rows = {}
    for fidelity in FIDELITIES:
        backend = {"fidelity": fidelity}
        if fidelity != "analytic":  # MuJoCo quadrotors bring their own attitude dynamics
            backend["attitude_lag"] = False
        rows[f"{run.name} on {fidelity}"] = [
            fly_episode(run.make_env(None, **backend), run.policy, s).metrics()
            for s in args.seeds]
        if args.stochastic:
            rows[f"{run.name} exploring on {fidelity}"] = [
                fly_episode(run.make_env(None, **backend), Exploring(run.policy, s), s)
                .metrics() for s in args.seeds]
    rows["backstepping on rigid_body"] = [
        run_episode(run.system, "backstepping", run.scenario, s).metrics for s in args.seeds]
    print(f"\n({time.perf_counter() - start:.0f} s)")
    tables.table(f"Held-out seeds {args.seeds[0]}..{args.seeds[-1]}, scenario {run.scenario}",
                 ["controller, backend", "RMS load error, mean ± std over seeds (mm)",
                  "worst seed (mm)", "/ analytic (same noise)", "crashes"])
    for name, metrics in rows.items():
        exploring = " exploring" if " exploring " in name else ""
        reference = _stats(rows[f"{run.name}{exploring} on analytic"])[0]
        mean, std, worst, crashes = _stats(metrics)
        tables.row(name, f"{mean:.2f} ± {std:.2g}", f"{worst:.2f}", f"{mean / reference:.2f}",
                   f"{crashes}/{len(metrics)}")
    tables.save(args.save)

if __name__ == "__main__":
    main(sys.argv[1:])
