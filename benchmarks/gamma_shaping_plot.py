"""γ and the cable angles over one dynamic-limit run of each controller, as a figure.

Flies ``acts/dynamic-limit`` (0.65 kg load, lateral sinusoid of 0.5 m amplitude) from the
``--theta`` symmetric shape at peak load acceleration ``--acc`` with each controller of
``--controllers`` (default: ``backstepping``, the fixed shape, and ``backstepping-gamma``,
the shaper that tilts the cone), seed ``--seed``, on the env's default ``rigid_body``
fidelity, and plots, against time, the env's dynamic capacity margin γ (N; with each
quadrotor's acceleration, the reward's term) and the three measured cable angles θ_i (deg),
one column per controller; a dashed line marks where the bench's failure rule
(``acts/dynamic-limit``: the load 0.3 m off its reference, or a crash) says control was
lost. The default (55°, 5 m/s²) is the rung where the fixed shape fails and the shaper
holds. Prints one line per controller: the failure time (or none) and the smallest γ.

Usage::

    python benchmarks/gamma_shaping_plot.py [--theta 55] [--acc 5] [--out FILE.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from multilift.evaluation.episodes import run_episode  # noqa: E402
from multilift.evaluation.experiments import dynamic_scenario, failure_index  # noqa: E402


def main(argv: list[str] | None = None) -> None:
    """Fly each controller once and write the figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--theta", type=float, default=55.0,
                        help="cable angle of the starting symmetric shape, deg (default 55)")
    parser.add_argument("--acc", type=float, default=5.0,
                        help="peak load acceleration of the sinusoid, m/s^2 (default 5)")
    parser.add_argument("--controllers", nargs="+",
                        default=["backstepping", "backstepping-gamma"],
                        help="ACTS baselines to fly (default: backstepping backstepping-gamma)")
    parser.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    parser.add_argument("--out", type=Path, default=Path("docs/results/gamma_shaping.png"),
                        help="figure file (default docs/results/gamma_shaping.png)")
    args = parser.parse_args(argv)

    scenario = dynamic_scenario(args.theta, args.acc)
    fig, axes = plt.subplots(2, len(args.controllers), sharex=True, sharey="row",
                             figsize=(4.5 * len(args.controllers), 5.5), squeeze=False)
    for col, name in enumerate(args.controllers):
        res = run_episode("acts", name, scenario, args.seed)
        rec = res.recorder
        t = np.asarray(rec.time)
        gamma = np.asarray(rec.capacity_margin)
        thetas = np.rad2deg(np.asarray(rec.actual)[:, 4::2])
        idx = failure_index(res)
        top, bottom = axes[0, col], axes[1, col]
        top.plot(t, gamma, color="tab:blue")
        top.axhline(0.0, color="black", lw=0.8)
        top.set_title(f"{name}: {args.theta:g}° start, {args.acc:g} m/s²")
        for i in range(thetas.shape[1]):
            style = ("-", "--", ":")[i % 3]
            bottom.plot(t, thetas[:, i], style, label=f"θ{i + 1}")
        if idx is not None:
            for ax in (top, bottom):
                ax.axvline(t[idx], color="tab:red", ls="--", lw=1.0)
        when = "held to the end" if idx is None else f"lost control at {t[idx]:.2f} s"
        until = gamma if idx is None else gamma[: idx + 1]
        print(f"{name}: {when}; smallest γ until then {np.nanmin(until):.2f} N")
        bottom.set_xlabel("time (s)")
    axes[0, 0].set_ylabel("capacity margin γ (N)")
    axes[1, 0].set_ylabel("cable angle θ_i (deg)")
    axes[1, 0].legend(loc="upper right", fontsize="small")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
