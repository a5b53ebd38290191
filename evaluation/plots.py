"""Plots (matplotlib, Agg) and videos (imageio) of benchmark runs."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in text)


def plot_tracking(result: Any, path: Path) -> Path:
    """Reference vs actual of every coordinate of one run (load position, then angles)."""
    rec = result.recorder
    t = np.asarray(rec.time)
    ref, act = np.asarray(rec.reference), np.asarray(rec.actual)
    mask = rec.angle_mask
    k = ref.shape[1]
    cols = 3
    rows = int(np.ceil(k / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(12, 2.4 * rows), sharex=True)
    for j, ax in enumerate(np.ravel(axes)):
        if j >= k:
            ax.axis("off")
            continue
        scale, unit = (np.rad2deg(1.0), "deg") if mask[j] else (1.0, "m")
        ax.plot(t, ref[:, j] * scale, "k--", lw=1, label="reference")
        ax.plot(t, act[:, j] * scale, lw=1.2, label="actual")
        name = rec.coordinate_names[j] if j < len(rec.coordinate_names) else f"q[{j}]"
        ax.set_ylabel(f"{name} ({unit})")
        if j == 0:
            ax.legend(fontsize=7)
    for ax in np.ravel(axes)[-cols:]:
        ax.set_xlabel("time (s)")
    fig.suptitle(f"{result.controller} on {result.scenario}, seed {result.seed}")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_error_histograms(results: list[Any], path: Path) -> Path:
    """Histogram of the load position error per scenario (all seeds pooled)."""
    groups: dict[str, list[float]] = {}
    for r in results:
        groups.setdefault(f"{r.controller} / {r.scenario}", []).extend(r.recorder.position_error)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for label, errs in groups.items():
        ax.hist(np.asarray(errs) * 1000, bins=60, histtype="step", label=label, density=True)
    ax.set_xlabel("load position error (mm)")
    ax.set_ylabel("density")
    ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_runs(results: list[Any], out_dir: Path) -> list[Path]:
    """Tracking plot of the first seed of each (controller, scenario), and histograms."""
    paths = []
    seen = set()
    for r in results:
        key = (r.controller, r.scenario)
        if key in seen:
            continue
        seen.add(key)
        paths.append(plot_tracking(r, out_dir / f"tracking_{_slug(r.controller)}_{_slug(r.scenario)}.png"))
    if results:
        paths.append(plot_error_histograms(results, out_dir / "position_error_histogram.png"))
    return paths


def plot_experiments(experiments: dict[str, Any], out_dir: Path) -> list[Path]:
    """theta_crash vs theta(gamma = 0) vs the seed (wrench limit), and the dynamic limit."""
    paths = []
    rows = experiments.get("acts/wrench-limit")
    if rows:
        m = [r["mass_kg"] for r in rows]
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(m, [r["theta_gamma_zero_deg"] for r in rows], "o-", label="theta(gamma=0), model")
        ax.plot(m, [r["theta_crash_deg"] for r in rows], "s-", label="theta_crash, simulation")
        ax.plot(m, [r["seed_theta_crash_deg"] for r in rows], "x--", label="theta_crash, seed")
        ax.set_xlabel("load mass (kg)")
        ax.set_ylabel("theta (deg)")
        ax.legend()
        fig.tight_layout()
        out_dir.mkdir(parents=True, exist_ok=True)
        path = out_dir / "wrench_limit.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths


def write_video(frames: list[np.ndarray], out_dir: Path, result: Any, fps: int = 30) -> Path:
    """Write frames as an MP4 (GIF if no ffmpeg) named after the run."""
    import imageio.v2 as imageio

    out_dir.mkdir(parents=True, exist_ok=True)
    stem = f"{_slug(result.controller)}_{_slug(result.scenario)}_seed{result.seed}"
    path = out_dir / f"{stem}.mp4"
    try:
        imageio.mimwrite(path, frames, fps=fps, macro_block_size=1)
    except Exception:  # noqa: BLE001 - no ffmpeg backend: fall back to GIF
        path = out_dir / f"{stem}.gif"
        imageio.mimwrite(path, frames, duration=1.0 / fps)
    return path
