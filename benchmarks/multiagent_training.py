"""Parameter-shared PPO on ACTS hover beside random actions and the classical baselines.

    python benchmarks/multiagent_training.py [RUN_DIR] [--seeds 100 101 ...]

Reads the run (default ``training/policies/acts-hover-shared-ppo``, trained by
``multilift train --multi-agent configs/train/acts_hover_shared.yaml``): its steps and
wall time from ``run.json``, its learning curve from ``eval.csv``. Then flies, on the
held-out seeds of the run's scenario, through the benchmark's episode loop
(:func:`multilift.evaluation.episodes.fly_episode`):

- the shared policy, each quadrotor acting on its own local observation
  (``policy:RUN``, the ``multilift bench --policy`` path);
- uniform random actions in [-1, 1] at the same action level (the floor "far better than
  random" is measured against);
- the decentralized classical baselines ``backstepping-decentralized`` (perfect links) and
  ``backstepping-nc`` (no links: the others' desired states), and centralized
  ``backstepping``.

Prints the learning curve and the table (markdown).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from multilift.evaluation.episodes import DIAGNOSTICS, fly_episode, run_episode
from multilift.evaluation.policies import load_policy_run
from multilift.training.sb3 import read_learning_curve

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_RUN = ROOT / "training" / "policies" / "acts-hover-shared-ppo"
BASELINES = ("backstepping-decentralized", "backstepping-nc", "backstepping")


class RandomActions:
    """Uniform random normalised actions (SB3 ``predict``), seeded per episode."""

    def __init__(self, size: int, seed: int) -> None:
        self.size, self.rng = size, np.random.default_rng(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """A fresh uniform draw in [-1, 1]."""
        return self.rng.uniform(-1.0, 1.0, self.size).astype(np.float32), state


def _row(name: str, metrics: list[dict]) -> str:
    rms = np.array([m["rms_position_error_m"] for m in metrics]) * 1000
    crashes = sum(bool(m["crashed"]) for m in metrics)
    return (f"| {name} | {rms.mean():.2f} ± {rms.std():.2g} | {rms.max():.2f} | "
            f"{crashes}/{len(metrics)} |")


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", nargs="?", default=str(DEFAULT_RUN))
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(100, 110)))
    args = parser.parse_args(argv)
    run_dir = Path(args.run)
    record = json.loads((run_dir / "run.json").read_text())
    run = load_policy_run(run_dir)
    extra = DIAGNOSTICS[run.system]
    probe = run.make_env(None)
    n = probe.unwrapped.truth.n
    probe.close()
    print(f"# {run_dir.name}: {record['trained_timesteps']:,} agent steps "
          f"({record['trained_timesteps'] // n:,} team steps of {n} agents), "
          f"{record['wall_time_s'] / 60:.1f} min; {describe()}\n")
    print("| agent steps | wall (min) | RMS load error (mm) | worst seed (mm) |\n|--:|--:|--:|--:|")
    for r in read_learning_curve(run_dir):
        print(f"| {r['timesteps']:,.0f} | {r['wall_time_s'] / 60:.1f} | "
              f"{r['rms_position_error_m'] * 1000:.1f} | "
              f"{r['max_rms_position_error_m'] * 1000:.1f} |")
    rows = {}
    start = time.perf_counter()
    rows[run.name] = [fly_episode(run.make_env(None, **extra), run.policy, s).metrics()
                      for s in args.seeds]
    metrics = []
    for s in args.seeds:
        env = run.make_env(None, **extra)
        metrics.append(fly_episode(env, RandomActions(env.action_space.shape[0], s),
                                   s).metrics())
    rows["random actions (same level)"] = metrics
    for ctrl in BASELINES:
        rows[ctrl] = [run_episode(run.system, ctrl, run.scenario, s).metrics
                      for s in args.seeds]
    print(f"\nheld-out seeds {args.seeds[0]}..{args.seeds[-1]}, scenario {run.scenario} "
          f"({time.perf_counter() - start:.0f} s)\n")
    print("| controller | RMS load error, mean ± std (mm) | worst seed (mm) | crashes |\n"
          "|---|---|---|---|")
    for name, ms in rows.items():
        print(_row(name, ms))


if __name__ == "__main__":
    main(sys.argv[1:])
