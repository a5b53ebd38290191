"""Plots (matplotlib, Agg) and videos (imageio) of benchmark runs."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import ArrayLike  # noqa: E402

from multilift.envs.core.system_spec import SYSTEM_SPECS  # noqa: E402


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


#: Most series drawn on one axis: the runs' plots facet by system and scenario to stay below.
MAX_SERIES_PER_AXIS = 10
_LINE_STYLES = ("-", "--", ":", "-.")


def series_styles(labels: list[str]) -> dict[str, dict[str, Any]]:
    """A distinct colour and line style per label, the same on every axis of a figure.

    Ten colours (``tab10``), then the next line style with the colours again.
    """
    return {label: {"color": f"C{i % 10}", "linestyle": _LINE_STYLES[(i // 10) % 4]}
            for i, label in enumerate(dict.fromkeys(labels))}


def facet_axes(n: int, cols: int = 3, size: tuple[float, float] = (4.2, 3.0)
               ) -> tuple[Any, list[Any]]:
    """A figure of ``n`` axes on a grid of ``cols`` columns (the unused cells hidden)."""
    cols = max(1, min(cols, n))
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(size[0] * cols, size[1] * rows + 0.6),
                             squeeze=False)
    flat = list(axes.ravel())
    for ax in flat[n:]:
        ax.axis("off")
    return fig, flat[:n]


def _by_scenario(results: list[Any]) -> dict[str, list[Any]]:
    """The runs per scenario, in the order of first appearance."""
    groups: dict[str, list[Any]] = {}
    for r in results:
        groups.setdefault(r.scenario, []).append(r)
    return groups


def plot_error_histograms(results: list[Any], path: Path) -> Path:
    """Histograms of the load position error: an axis per scenario, a series per controller.

    All seeds of a (controller, scenario) are pooled; a controller has the same colour on
    every axis. Give it the runs of one system (:func:`plot_runs` writes one figure each).
    """
    styles = series_styles([r.controller for r in results])
    groups = _by_scenario(results)
    fig, axes = facet_axes(len(groups))
    for ax, (scenario, runs) in zip(axes, groups.items(), strict=True):
        errs: dict[str, list[float]] = {}
        for r in runs:
            errs.setdefault(r.controller, []).extend(r.recorder.position_error)
        for ctrl, e in errs.items():
            ax.hist(np.asarray(e) * 1000, bins=60, histtype="step", density=True,
                    label=ctrl, lw=1.2, **styles[ctrl])
        ax.set_title(scenario, fontsize=9)
        ax.set_xlabel("load position error (mm)")
        ax.set_ylabel("density")
        ax.legend(fontsize=7)
    fig.suptitle(f"{results[0].system}: load position error, all seeds" if results else "")
    return _save(fig, path)


def plot_bearing_errors(results: list[Any], path: Path) -> Path:
    """RMS bearing error per edge against time: an axis per scenario, first seed of each."""
    styles = series_styles([r.controller for r in results])
    groups = _by_scenario(results)
    fig, axes = facet_axes(len(groups))
    for ax, (scenario, runs) in zip(axes, groups.items(), strict=True):
        seen = set()
        for r in runs:
            if r.controller in seen:
                continue
            seen.add(r.controller)
            ax.semilogy(r.recorder.time, r.recorder.bearing_error, label=r.controller, lw=1.2,
                        **styles[r.controller])
        ax.axhline(runs[0].recorder.threshold, color="k", lw=0.8, ls="--",
                   label="convergence threshold")
        ax.set_title(scenario, fontsize=9)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("RMS bearing error per edge")
        ax.legend(fontsize=7)
    fig.suptitle("bearing formations: bearing error, first seed")
    return _save(fig, path)


def _save(fig: Any, path: Path) -> Path:
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


@cache
def paper_hinf_gamma() -> tuple[float, float]:
    """(gamma, gamma / 2) of Theorem 1 for the Fly-Crane paper's bounds (tuner, (20))."""
    from multilift.controllers.hinf_tuning import tune_hinf_gain
    from multilift.evaluation.paper_tables import FLYCRANE_PAPER_BOUNDS as PAPER_BOUNDS

    b = PAPER_BOUNDS  # the bounds by name (a dict of floats: no mode, no solver)
    res = tune_hinf_gain(delta2=b["delta2"], iota2=b["iota2"], rho2=b["rho2"], k_r=b["k_r"])
    return res.gamma, res.gamma_proof


def _title(result: Any, what: str) -> str:
    return f"{what}: {result.controller} on {result.scenario}, seed {result.seed}"


def plot_hinf(result: Any, path: Path, gamma: tuple[float, float] | None = None) -> Path:
    """Tracking errors of a Fly-Crane run against gamma ||w|| (the paper's Figs. 6, 8).

    Top: ||e_q|| beside gamma ||w|| over time, and the running L2 gain
    sqrt(int |e_q|^2 / int |w|^2) beside gamma and gamma / 2 (Theorem 1, eq. (15)).
    Below: the components of e_q = q_d - q (position, attitude, cable-pair angles).

    Args:
        result: An ``EpisodeResult`` whose recorder has ``eq_norm`` and ``w_norm``.
        path: PNG to write.
        gamma: (gamma, gamma_proof); ``None`` for the tuner's at the paper's bounds.
    """
    rec = result.recorder
    g, g_proof = gamma if gamma is not None else paper_hinf_gamma()
    t = np.asarray(rec.time)
    e, w = np.asarray(rec.eq_norm), np.asarray(rec.w_norm)
    err = np.asarray(rec.coordinate_error)
    fig, axes = plt.subplots(2, 3, figsize=(14, 6.5), sharex=True)
    ax = axes[0, 0]
    ax.semilogy(t, np.maximum(g * w, 1e-6), color="C1", lw=1, label=r"$\gamma\,\|w\|$")
    ax.semilogy(t, np.maximum(e, 1e-6), color="C0", lw=1.2, label=r"$\|e_q\|$")
    ax.set_ylabel("norm")
    ax.set_title(rf"$\|e_q\|$ vs $\gamma\|w\|$, $\gamma$ = {g:.2f}", fontsize=10)
    ax.legend(fontsize=8)
    ax = axes[0, 1]
    e2, w2 = np.cumsum(e**2), np.cumsum(w**2)
    ok = w2 > 0
    ratio = np.full_like(t, np.nan)
    ratio[ok] = np.sqrt(e2[ok] / w2[ok])
    ax.semilogy(t, ratio, color="C0", lw=1.2, label=r"$\sqrt{\int|e_q|^2 / \int|w|^2}$")
    ax.axhline(g, color="C1", ls="--", lw=1, label=rf"$\gamma$ = {g:.2f}")
    ax.axhline(g_proof, color="C3", ls=":", lw=1, label=rf"$\gamma/2$ = {g_proof:.2f}")
    gain = result.metrics.get("hinf_ratio_max")
    ax.set_title(f"running L2 gain (max after 1 s: {gain:.3g})" if gain is not None
                 else "running L2 gain", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    names = rec.coordinate_names or tuple(f"q[{j}]" for j in range(err.shape[1]))
    groups = [
        (axes[0, 2], slice(0, 3), 100.0, "position error (cm)"),
        (axes[1, 0], slice(3, 6), np.rad2deg(1.0), "attitude error (deg)"),
        (axes[1, 1], slice(6, 9), np.rad2deg(1.0), "cable-pair angle error (deg)"),
    ]
    for ax, idx, scale, label in groups:
        for j in range(idx.start, idx.stop):
            ax.plot(t, err[:, j] * scale, lw=1, label=names[j])
        ax.set_ylabel(label)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.legend(fontsize=8, ncol=3)
    ax = axes[1, 2]
    ax.plot(t, np.asarray(rec.position_error) * 100.0, lw=1.2, color="k")
    ax.set_ylabel("load position error |e_p| (cm)")
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    fig.suptitle(_title(result, "tracking errors"))
    return _save(fig, path)


def plot_conditions(result: Any, path: Path) -> Path:
    """Terms of conditions (12)-(14) of Theorem 1 along a Fly-Crane run (paper's Fig. 5).

    ||dJ^T dJ||, lambda_min(J^T J) and ||J_dot^T J_dot|| at the true state, beside the
    bounds along the planned trajectory (with the verdicts' margin) and the paper's.
    """
    from multilift.evaluation.metrics import BOUND_MARGIN
    from multilift.evaluation.paper_tables import FLYCRANE_PAPER_BOUNDS as PAPER_BOUNDS

    rec = result.recorder
    m = result.metrics
    t = np.asarray(rec.time)
    loose = 1.0 + BOUND_MARGIN
    panels = [
        ("(12)", r"$\|\Delta J^T \Delta J\|$", rec.delta2, "planned_delta2", loose,
         "delta2", r"\delta^2", "condition_12_ok"),
        ("(13)", r"$\lambda_{min}(J^T J)$", rec.iota2, "planned_iota2", 1.0 / loose,
         "iota2", r"\iota^2", "condition_13_ok"),
        ("(14)", r"$\|\dot J^T \dot J\|$ (1/s$^2$)", rec.rho2, "planned_rho2", loose,
         "rho2", r"\rho^2", "condition_14_ok"),
    ]
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8), sharex=True)
    for ax, (eq, label, series, key, factor, paper_key, sym, ok_key) in zip(
        axes, panels, strict=True
    ):
        ax.plot(t, series, lw=1.2, color="C0", label="along the run")
        planned = m.get(key)
        if planned is not None:
            ax.axhline(planned, color="C2", ls="--", lw=1,
                       label=rf"planned ${sym}$ = {planned:.3g}")
            ax.axhline(planned * factor, color="C2", ls=":", lw=1,
                       label=f"planned, {BOUND_MARGIN:.0%} margin")
        ax.axhline(PAPER_BOUNDS[paper_key], color="C3", ls="-.", lw=1,
                   label=rf"paper ${sym}$ = {PAPER_BOUNDS[paper_key]:g}")
        levels = [PAPER_BOUNDS[paper_key], float(np.max(series)) if len(series) else 0.0]
        if planned is not None:
            levels.append(planned * max(factor, 1.0))
        ax.set_ylim(0.0, 1.15 * max(levels))
        verdict = {True: "holds", False: "fails", None: "-"}[m.get(ok_key)]
        ax.set_title(f"condition {eq}: {verdict}", fontsize=10)
        ax.set_ylabel(label)
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, framealpha=0.85)
    fig.suptitle(_title(result, "conditions (12)-(14)"))
    return _save(fig, path)


def plot_velocity_tracking(result: Any, path: Path) -> Path:
    """Reference v_R* against actual v_R of each vehicle, per axis (paper's Figs. 9-12 c)."""
    rec = result.recorder
    t = np.asarray(rec.time)
    v_ref, v_r = np.asarray(rec.v_ref), np.asarray(rec.v_r)
    n = v_r.shape[1]
    fig, axes = plt.subplots(n, 3, figsize=(13, 2.3 * n + 0.6), sharex=True)
    axes = np.atleast_2d(axes)
    for i in range(n):
        for k, axis in enumerate("xyz"):
            ax = axes[i, k]
            ax.plot(t, v_ref[:, i, k], "k--", lw=1, label=r"$v_R^*$")
            ax.plot(t, v_r[:, i, k], lw=1.1, color="C0", label=r"$v_R$")
            ax.set_ylabel(f"vehicle {i + 1} $v_{axis}$ (m/s)")
            ax.grid(alpha=0.3)
            if i == 0 and k == 0:
                ax.legend(fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.suptitle(_title(result, "vehicle velocity tracking"))
    return _save(fig, path)


def plot_runs(results: list[Any], out_dir: Path) -> list[Path]:
    """Plots of the first seed of each (controller, scenario), and histograms per system.

    Every run gets its tracking plot; Fly-Crane runs also get the paper's figures:
    errors against gamma ||w|| (:func:`plot_hinf`), conditions (12)-(14)
    (:func:`plot_conditions`) and the vehicles' velocity tracking
    (:func:`plot_velocity_tracking`, at the ``velocity`` level).
    """
    paths = []
    seen = set()
    formation = [r for r in results if not SYSTEM_SPECS[r.system].capabilities.has_load]
    results = [r for r in results if SYSTEM_SPECS[r.system].capabilities.has_load]
    if formation:
        paths.append(plot_bearing_errors(formation, out_dir / "formation_bearing_error.png"))
    for r in results:
        key = (r.controller, r.scenario)
        if key in seen:
            continue
        seen.add(key)
        stem = f"{_slug(r.controller)}_{_slug(r.scenario)}"
        paths.append(plot_tracking(r, out_dir / f"tracking_{stem}.png"))
        rec = r.recorder
        if getattr(rec, "eq_norm", None):
            paths.append(plot_hinf(r, out_dir / f"hinf_{stem}.png"))
        if getattr(rec, "delta2", None):
            paths.append(plot_conditions(r, out_dir / f"conditions_{stem}.png"))
        if getattr(rec, "v_ref", None) and len(rec.v_ref) == len(rec.time):
            paths.append(plot_velocity_tracking(r, out_dir / f"velocity_{stem}.png"))
    for system in dict.fromkeys(r.system for r in results):
        paths.append(plot_error_histograms([r for r in results if r.system == system],
                                           out_dir / f"position_error_histogram_{system}.png"))
    return paths


def plot_experiments(experiments: dict[str, Any], out_dir: Path) -> list[Path]:
    """theta_crash vs theta(gamma = 0) vs the paper (wrench limit), and the dynamic limit."""
    paths = []
    rows = experiments.get("acts/wrench-limit")
    if rows:
        flyers = list(dict.fromkeys(r.get("controller", "backstepping") for r in rows))
        first = [r for r in rows if r.get("controller", "backstepping") == flyers[0]]
        m = [r["mass_kg"] for r in first]
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(m, [r["theta_gamma_zero_deg"] for r in first], "o-",
                label="theta(gamma=0), model")
        for flyer in flyers:
            own = [r for r in rows if r.get("controller", "backstepping") == flyer]
            ax.plot([r["mass_kg"] for r in own],
                    [np.nan if r["theta_crash_deg"] is None else r["theta_crash_deg"]
                     for r in own], "s-", label=f"theta_crash, {flyer}")
        ax.plot(m, [r["paper_theta_crash_deg"] for r in first], "x--",
                label="theta_crash, paper")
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
    images: list[ArrayLike] = list(frames)  # imageio types a list of array-likes
    try:
        imageio.mimwrite(path, images, fps=fps, macro_block_size=1)
    except Exception:  # noqa: BLE001 - no ffmpeg backend: fall back to GIF
        path = out_dir / f"{stem}.gif"
        imageio.mimwrite(path, images, duration=1.0 / fps)
    return path
