"""Learning curves of the committed policies: held-out RMS load error against env steps.

    python benchmarks/learning_curves.py [RUN_DIR ...]

Reads each run's ``eval.csv`` (written by ``multilift train`` at every ``eval_every``
steps: the deterministic policy on the held-out ``eval_seeds``), prints the table and
writes ``learning_curve.png`` into the run folder. Default: every run under
``training/policies/``. ``--against-wall FILE`` also draws every run's curve in one plot
against training wall time (minutes), for the fast configs beside the long runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from multilift.training.sb3 import read_learning_curve  # noqa: E402

ROOT = Path(__file__).resolve().parents[1] / "training" / "policies"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("runs", nargs="*", type=Path, metavar="RUN_DIR",
                        help="training run folders holding eval.csv (default: every run "
                             "under training/policies/)")
    parser.add_argument("--against-wall", type=Path, metavar="FILE",
                        help="also plot every run's curve against wall time into FILE")
    args = parser.parse_args(argv)
    runs = args.runs or sorted(p for p in ROOT.iterdir() if (p / "eval.csv").exists())
    if args.against_wall is not None:
        plot_against_wall(runs, args.against_wall)
    for run in runs:
        rows = read_learning_curve(run)
        print(f"\n{run.name}\n| steps (policy actions) | wall (min) | RMS load error (mm) |"
              " worst seed (mm) | crashed |\n|--:|--:|--:|--:|--:|")
        for r in rows:
            print(f"| {r['timesteps']:,.0f} | {r['wall_time_s'] / 60:.1f} | "
                  f"{r['rms_position_error_m'] * 1000:.1f} | "
                  f"{r['max_rms_position_error_m'] * 1000:.1f} | {r['crash_fraction']:.0%} |")
        fig, ax = plt.subplots(figsize=(5, 3.2), layout="constrained")
        steps = [r["timesteps"] for r in rows]
        ax.semilogy(steps, [r["rms_position_error_m"] * 1000 for r in rows], "o-",
                    label="mean over held-out seeds")
        ax.semilogy(steps, [r["max_rms_position_error_m"] * 1000 for r in rows], "--",
                    label="worst seed")
        ax.set_xlabel("steps (policy actions)")
        ax.set_ylabel("RMS load error (mm)")
        ax.set_title(run.name)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.savefig(run / "learning_curve.png", dpi=110)
        plt.close(fig)


def plot_against_wall(runs: list[Path], path: Path) -> None:
    """One plot: each run's held-out RMS load error against its training wall time."""
    fig, ax = plt.subplots(figsize=(6, 3.6), layout="constrained")
    for run in runs:
        rows = read_learning_curve(run)
        ax.semilogy([r["wall_time_s"] / 60 for r in rows],
                    [r["rms_position_error_m"] * 1000 for r in rows], "o-", label=run.name)
    ax.set_xscale("log")
    ax.set_xlabel("training wall time (min)")
    ax.set_ylabel("RMS load error (mm), held-out seeds")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
