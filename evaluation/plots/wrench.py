"""Figures of the wrench report: the paper's thrust, tension and wrench spaces, gamma(theta)."""

from __future__ import annotations

from itertools import product
from pathlib import Path
from typing import Any

import numpy as np

from multilift.envs.models.wrench import thrust_magnitudes
from multilift.evaluation.wrench_report import (
    acts_home_and_model,
    home_azimuths,
    symmetric_static_state,
)


def _draw_box(ax: Any, lo: np.ndarray, hi: np.ndarray, color: str) -> None:
    """Draw the 12 edges of the box [lo, hi] (3D)."""
    corners = np.array(list(product(*zip(lo, hi, strict=True))))
    for a, b in product(range(8), range(8)):
        if a < b and np.count_nonzero(corners[a] != corners[b]) == 1:
            ax.plot(*np.stack([corners[a], corners[b]]).T, color=color, lw=1.2)


def _draw_zonotope(ax: Any, W: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
    """Draw the zonotope {W t : lo <= t <= hi} (3D) as its convex hull."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    from scipy.spatial import ConvexHull

    vertices = np.array([W @ np.where(bits, hi, lo) for bits in product((0, 1), repeat=len(lo))])
    hull = ConvexHull(vertices)
    faces = Poly3DCollection(
        vertices[hull.simplices],
        alpha=0.25,
        facecolor="tab:blue",
        edgecolor="tab:blue",
        linewidth=0.3,
    )
    ax.add_collection3d(faces)
    ax.auto_scale_xyz(*vertices.T)


def plot_wrench(report: dict[str, Any], out_dir: str | Path) -> list[Path]:
    """Draw the paper's figures A-C and gamma over theta (matplotlib, no display needed).

    ``wrench_spaces.png``: A) thrust space (box [f_min, f_bar]^n with the thrusts the
    static load needs), B) tension space (box [t_min, t_bar]^m with the static tensions),
    C) available wrench set (zonotope, eq. (3)) with the required wrench, all at the theta
    of maximum gamma (A and B need n = m = 3). ``gamma_over_theta.png``: the sweep with
    gamma = 0, the best theta and theta(gamma = 0) marked.

    Args:
        report: A :func:`wrench_report` dict.
        out_dir: Folder to write into (created).

    Returns:
        Paths of the written PNG files.
    """
    from matplotlib.figure import Figure

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    home, model = acts_home_and_model(report["system"], report["mass_kg"])
    theta = np.radians(report["theta_at_gamma_max_deg"])
    state = symmetric_static_state(model, theta, home_azimuths(home))
    t_lo = np.full(model.m, report["t_min_n"])

    fig = Figure(figsize=(15, 5), layout="constrained")
    panels = []
    if model.n == 3 and model.m == 3:
        ax = fig.add_subplot(1, 3, 1, projection="3d")
        _draw_box(ax, model.min_thrust, model.max_thrust, "tab:green")
        ax.scatter(*thrust_magnitudes(model, state["tensions"], state["u"]), color="k")
        panels.append((ax, "A) thrust space", "f"))
        ax = fig.add_subplot(1, 3, 2, projection="3d")
        _draw_box(ax, t_lo, state["t_max"], "tab:orange")
        ax.scatter(*state["tensions"], color="k")
        panels.append((ax, "B) tension space", "t"))
    ax = fig.add_subplot(1, 3, 3, projection="3d")
    _draw_zonotope(ax, state["W"], t_lo, state["t_max"])
    ax.scatter(*state["w"], color="r", s=30, label="required wrench")
    ax.legend(loc="upper left")
    panels.append((ax, "C) wrench space", "w"))
    for ax, title, sym in panels:
        ax.set_title(title)
        ax.set_xlabel(f"{sym}1" if sym != "w" else "f_x (N)")
        ax.set_ylabel(f"{sym}2" if sym != "w" else "f_y (N)")
        ax.set_zlabel(f"{sym}3" if sym != "w" else "f_z (N)")
    fig.suptitle(
        f"{report['system']}, load {report['mass_kg']:.2f} kg, theta "
        f"{report['theta_at_gamma_max_deg']:.1f} deg, gamma {report['gamma_max']:.2f} N"
    )
    spaces = out / "wrench_spaces.png"
    fig.savefig(spaces, dpi=110)

    fig = Figure(figsize=(6, 4), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(
        [r["theta_deg"] for r in report["sweep"]],
        [r["gamma"] for r in report["sweep"]],
        color="tab:blue",
    )
    ax.axhline(0.0, color="k", lw=0.8)
    ax.axvline(report["theta_at_gamma_max_deg"], color="tab:green", ls="--", label="max gamma")
    if report["theta_at_gamma_zero_deg"] is not None:
        ax.axvline(report["theta_at_gamma_zero_deg"], color="tab:red", ls="--", label="gamma = 0")
    ax.set_xlabel("theta (deg)")
    ax.set_ylabel("capacity margin gamma (N)")
    ax.set_title(f"{report['system']}, load {report['mass_kg']:.2f} kg")
    ax.legend()
    curve = out / "gamma_over_theta.png"
    fig.savefig(curve, dpi=110)
    return [spaces, curve]
