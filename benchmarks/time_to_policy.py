"""Time to a policy: ``multilift train`` from start to saved model, then its benchmark.

    python benchmarks/time_to_policy.py [--configs configs/train/acts_hover_fast.yaml ...]
        [--out runs/time-to-policy] [--seeds 100 ... 109]

For each config, runs ``multilift train CONFIG --out OUT/<stem>`` in a fresh process and
times it from launch to exit (imports, the compile from a warm cache, training, the final
evaluation and the saved ``model.zip``), then flies the policy on MuJoCo ``rigid_body``
beside its baseline with ``multilift bench --policy OUT/<stem> --fidelity rigid_body``
on the held-out ``--seeds`` (training seeds copies ``0 ... n_envs - 1``; the periodic
evaluation used ``eval_seeds``), and prints one table: wall time, env-steps/s and the
held-out errors of the policy and the baseline per scenario.

The configs' targets (issue: fast learning): ACTS hover on rigid_body mean at most 5 mm,
every seed at most 1 cm, no crash, within 60 s; the Fly-Crane residual -80 % on both
disturbance scenarios and nominal at most the baseline + 2 mm, within 3 min.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402

#: Per config: the baseline and the scenarios of its table.
TABLES: dict[str, tuple[str, list[str]]] = {
    "acts_hover_fast": ("backstepping", ["acts/hover"]),
    "flycrane_residual_fast": ("robust-kinematic", ["flycrane/random-disturbance",
                                                    "flycrane/disturbance",
                                                    "flycrane/nominal"]),
}
MULTILIFT = [sys.executable, "-m", "multilift.cli"]


def train(config: Path, out: Path) -> float:
    """Run ``multilift train`` in a fresh process; its wall time (s), launch to exit."""
    start = time.perf_counter()
    subprocess.run([*MULTILIFT, "train", str(config), "--out", str(out)], check=True)
    return time.perf_counter() - start


def bench(run: Path, baseline: str, scenarios: list[str], seeds: list[int]
          ) -> list[dict[str, Any]]:
    """The rows of ``multilift bench --policy run --fidelity rigid_body``."""
    out = run / "bench-rigid-body"
    subprocess.run([*MULTILIFT, "bench", "--policy", str(run), "--controllers", baseline,
                    "--scenarios", *scenarios, "--fidelity", "rigid_body", "--seeds",
                    *map(str, seeds), "--out", str(out)], check=True,
                   stdout=subprocess.DEVNULL)
    return json.loads((out / "results.json").read_text())["runs"]


def summarize(rows: list[dict[str, Any]], controller: str, scenario: str
              ) -> tuple[float, float, int]:
    """Mean and worst RMS load error (mm) and crashes of one controller on a scenario."""
    mine = [r["metrics"] for r in rows if r["controller"] == controller
            and r["scenario"] == scenario]
    errors = [m["rms_position_error_m"] * 1000 for m in mine]
    return sum(errors) / len(errors), max(errors), sum(bool(m["crashed"]) for m in mine)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--configs", nargs="+", type=Path,
                        default=[ROOT / "configs/train" / f"{k}.yaml" for k in TABLES])
    parser.add_argument("--out", type=Path, default=Path("runs/time-to-policy"))
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(100, 110)))
    args = parser.parse_args(argv)
    print(describe())
    lines = []
    for config in args.configs:
        run = args.out / f"{config.stem}-{time.strftime('%Y%m%d-%H%M%S')}"
        wall = train(config, run)
        record = json.loads((run / "run.json").read_text())
        steps = record["trained_timesteps"]
        baseline, scenarios = TABLES[config.stem]
        rows = bench(run, baseline, scenarios, args.seeds)
        policy = f"policy:{run.name}"
        for scenario in scenarios:
            pm, pw, pc = summarize(rows, policy, scenario)
            bm, bw, bc = summarize(rows, baseline, scenario)
            lines.append(f"| {config.stem} | {wall:.0f} | {steps / wall:,.0f} | {scenario} | "
                         f"{pm:.2f} (worst {pw:.2f}, {pc} crashed) | {baseline} {bm:.2f} "
                         f"(worst {bw:.2f}, {bc} crashed) | {pm / bm - 1:+.0%} |")
    print(f"\nheld-out seeds {args.seeds[0]}-{args.seeds[-1]}, flown on rigid_body; wall: "
          "multilift train from launch to exit\n")
    print("| config | wall (s) | policy steps/s (whole run) | scenario | policy RMS load "
          "error (mm) | baseline (mm) | change |")
    print("|---|--:|--:|---|---|---|--:|")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
