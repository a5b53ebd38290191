"""Wrench analysis report of an ACTS-type system (``multilift wrench SYSTEM --mass KG``).

The ACTS seed's configuration study: every cable at a common polar angle theta from
the vertical, at the azimuths of the config's home (0/120/240 deg for ACTS), the
quadrotor mass and f_bar of the config, t_min = 0, and the capacity margin gamma of the
static load over theta; the best theta, the theta above it where gamma falls to zero,
and the heaviest load the team can hold.

Comparison with the seed ("Wrench Analysis - Results"), from :func:`seed_table`:

    mass (kg)              1.15   1.35   1.65   1.85   2.05   2.15
    gamma_bar (N)  seed     3.7    2.8    1.6    1.0    0.5    0.25
                   here    3.68   2.79   1.62   0.97   0.45   0.25
    theta(gamma=0) seed      71     67     58     51     40     34
    (deg)          here    71.5   66.9   58.5   51.2   41.4   34.7

The prototype's values are reproduced with the config's 1.05 kg quadrotors, 18 N
thrust, g = 9.81 m/s^2 and t_min = 0; no other mass or bound was needed. gamma_bar
rounds to the seed's printed value at every load. theta(gamma = 0) is within 0.7 deg
except at 2.05 kg (41.4 deg against 40): for heavy loads the root is sensitive to the
load, about 60 deg/kg at 2.05 kg (21 deg/kg at 1.15 kg), so 23 g more effective load
(a hook, cable mass, a thrust calibration error) gives the seed's 40 deg. A t_min of
up to 1 N changes nothing: at the crossing the limiting facet is t_bar, not t_min. The
seed's gamma_bar is the maximum over all theta (for 2.05 and 2.15 kg it lies below
its theta_min = 35 deg), and its 2.15 kg "ACTS limit" is the limit load with
theta >= 35 deg (2.146 kg here; without that bound the team could hold 2.355 kg with
nearly vertical cables).
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import product
from pathlib import Path
from typing import Any

import numpy as np

from multilift.envs.config import ACTSHome, load_system_config
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.wrench import (
    best_configuration,
    limit_load,
    margin_from_directions,
    margin_over_theta,
    symmetric_directions,
    thrust_magnitudes,
    zero_margin_angle,
)

#: ACTS seed, "Wrench Analysis - Results": load (kg), max gamma (N), theta(gamma=0) and
#: theta_crash (deg).
SEED_TABLE: tuple[tuple[float, float, float, float], ...] = (
    (1.15, 3.7, 71.0, 70.0),
    (1.35, 2.8, 67.0, 65.0),
    (1.65, 1.6, 58.0, 60.0),
    (1.85, 1.0, 51.0, 55.0),
    (2.05, 0.5, 40.0, 50.0),
    (2.15, 0.25, 34.0, 35.0),
)
SEED_THETA_MIN_DEG = 35.0  # seed: "theta_min = 35 deg due to collisions"
DEFAULT_THETAS_DEG: tuple[float, ...] = tuple(float(x) for x in np.arange(1.0, 90.0, 1.0))


def _acts_model(system: str, mass: float | None) -> tuple[ACTSHome, CableSystemModel]:
    """Home (cable angles) and model of an ACTS-type system, load mass overridden."""
    cfg = (
        load_system_config(system)
        if mass is None
        else load_system_config(system, load={"mass": mass})
    )
    if not isinstance(cfg.home, ACTSHome):
        raise ValueError(f"wrench report needs an ACTS-type system (cable angles), got {system!r}")
    return cfg.home, CableSystemModel.from_config(cfg)


def _azimuths(home: ACTSHome) -> np.ndarray:
    """Cable azimuths (rad) of an ACTS home."""
    return np.radians([phi for phi, _ in home.cable_angles_deg])


def _static_state(model: CableSystemModel, theta: float, azimuths: np.ndarray) -> dict[str, Any]:
    """u, W, tension bounds and static tensions of the symmetric configuration at theta.

    The tensions are the minimum-norm solution of ``W t = w`` (the unique one when W is
    invertible; equal shares where the cables are vertical).
    """
    u = symmetric_directions(theta, azimuths)
    W, w = model.wrench_matrix(u), model.required_wrench()
    return {
        "u": u,
        "W": W,
        "w": w,
        "t_max": model.max_tensions(u),
        "tensions": np.linalg.lstsq(W, w, rcond=None)[0],
    }


def wrench_report(
    system: str = "acts",
    mass: float | None = None,
    thetas_deg: Sequence[float] = DEFAULT_THETAS_DEG,
    t_min: float = 0.0,
    theta_min_deg: float = SEED_THETA_MIN_DEG,
) -> dict[str, Any]:
    """Capacity margin of the symmetric configuration over theta, as a JSON-ready dict.

    Args:
        system: Name of a shipped ACTS-type config (``acts``).
        mass: Load mass (kg); None keeps the config's.
        thetas_deg: Polar angles of the sweep (deg); their range bounds the searches.
        t_min: Lower tension bound (N).
        theta_min_deg: Smallest usable theta (deg, the seed's collision bound) for
            ``limit_load_kg``.

    Returns:
        ``system``, ``mass_kg``, ``quadrotor_mass_kg``, ``max_thrust_n``, ``t_min_n``,
        ``azimuths_deg``; ``sweep`` (list of ``{"theta_deg", "gamma", "tension_n",
        "max_tension_n"}``, gamma in N); ``gamma_max`` (N), ``theta_at_gamma_max_deg``,
        ``theta_at_gamma_zero_deg`` (None if gamma never falls to zero above the best
        theta); ``home`` (``theta_deg`` list and ``gamma`` at the config's home);
        ``theta_min_deg``, ``limit_load_kg`` (theta >= theta_min) and
        ``limit_load_any_theta_kg``; ``seed`` (the seed's table row for this mass, or
        None).

    Raises:
        ValueError: if the system is not ACTS-type (its home gives no cable angles).
    """
    home, model = _acts_model(system, mass)
    azimuths = _azimuths(home)
    thetas = np.radians(np.asarray(thetas_deg, dtype=float))
    bounds = (float(thetas.min()), float(thetas.max()))
    gammas = margin_over_theta(model, thetas, azimuths, t_min=t_min)
    theta_best, gamma_max = best_configuration(model, bounds, azimuths, t_min=t_min)
    theta_zero = zero_margin_angle(model, bounds, azimuths, t_min=t_min)
    sweep = []
    for theta, gamma in zip(thetas, gammas, strict=True):
        state = _static_state(model, theta, azimuths)
        sweep.append(
            {
                "theta_deg": float(np.degrees(theta)),
                "gamma": float(gamma),
                "tension_n": float(state["tensions"][0]),
                "max_tension_n": float(state["t_max"][0]),
            }
        )
    home_theta = np.radians([th for _, th in home.cable_angles_deg])
    limit_bounds = (max(np.radians(theta_min_deg), bounds[0]), bounds[1])
    return {
        "system": system,
        "mass_kg": float(model.load_mass),
        "quadrotor_mass_kg": float(model.quad_mass[0]),
        "max_thrust_n": float(model.max_thrust[0]),
        "t_min_n": float(t_min),
        "azimuths_deg": [float(a) for a in np.degrees(azimuths)],
        "sweep": sweep,
        "gamma_max": gamma_max,
        "theta_at_gamma_max_deg": float(np.degrees(theta_best)),
        "theta_at_gamma_zero_deg": None if theta_zero is None else float(np.degrees(theta_zero)),
        "home": {
            "theta_deg": [float(th) for _, th in home.cable_angles_deg],
            "gamma": margin_from_directions(
                model, symmetric_directions(home_theta, azimuths), t_min=t_min
            ),
        },
        "theta_min_deg": float(theta_min_deg),
        "limit_load_kg": limit_load(model, limit_bounds, azimuths, t_min=t_min),
        "limit_load_any_theta_kg": limit_load(model, bounds, azimuths, t_min=t_min),
        "seed": next(
            (row for row in _seed_rows() if np.isclose(row["mass_kg"], model.load_mass)), None
        ),
    }


def _seed_rows() -> list[dict[str, float]]:
    return [
        {"mass_kg": m, "gamma_max_n": g, "theta_at_gamma_zero_deg": z, "theta_crash_deg": c}
        for m, g, z, c in SEED_TABLE
    ]


def seed_table(system: str = "acts", t_min: float = 0.0) -> list[dict[str, float | None]]:
    """The seed's wrench-analysis table recomputed, beside the seed's values.

    Returns:
        One row per seed load: ``mass_kg``, ``gamma_max_n``, ``theta_at_gamma_max_deg``,
        ``theta_at_gamma_zero_deg`` (computed), ``seed_gamma_max_n``,
        ``seed_theta_at_gamma_zero_deg``, ``seed_theta_crash_deg`` (the seed's).
    """
    rows: list[dict[str, float | None]] = []
    for seed in _seed_rows():
        home, model = _acts_model(system, seed["mass_kg"])
        azimuths = _azimuths(home)
        theta_best, gamma_max = best_configuration(model, azimuths=azimuths, t_min=t_min)
        theta_zero = zero_margin_angle(model, azimuths=azimuths, t_min=t_min)
        rows.append(
            {
                "mass_kg": seed["mass_kg"],
                "gamma_max_n": gamma_max,
                "theta_at_gamma_max_deg": float(np.degrees(theta_best)),
                "theta_at_gamma_zero_deg": None
                if theta_zero is None
                else float(np.degrees(theta_zero)),
                "seed_gamma_max_n": seed["gamma_max_n"],
                "seed_theta_at_gamma_zero_deg": seed["theta_at_gamma_zero_deg"],
                "seed_theta_crash_deg": seed["theta_crash_deg"],
            }
        )
    return rows


def _fmt(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def format_wrench_report(report: dict[str, Any]) -> str:
    """Human-readable text of :func:`wrench_report`: summary and a gamma-over-theta table."""
    lines = [
        f"Wrench analysis: {report['system']}, load {report['mass_kg']:.3f} kg, "
        f"quadrotors {report['quadrotor_mass_kg']:.3f} kg / {report['max_thrust_n']:.1f} N, "
        f"t_min {report['t_min_n']:.2f} N",
        f"  max gamma           {report['gamma_max']:8.3f} N  at theta "
        f"{report['theta_at_gamma_max_deg']:.2f} deg",
        f"  theta(gamma = 0)    {_fmt(report['theta_at_gamma_zero_deg'], '8.2f')} deg",
        f"  home (theta {report['home']['theta_deg']} deg): gamma {report['home']['gamma']:.3f} N",
        f"  limit load          {report['limit_load_kg']:8.3f} kg  (theta >= "
        f"{report['theta_min_deg']:.0f} deg); {report['limit_load_any_theta_kg']:.3f} kg "
        "any theta",
    ]
    seed = report.get("seed")
    if seed:
        lines.append(
            f"  seed                gamma_bar {seed['gamma_max_n']} N, theta(gamma=0) "
            f"{seed['theta_at_gamma_zero_deg']:.0f} deg, theta_crash "
            f"{seed['theta_crash_deg']:.0f} deg"
        )
    lines += ["", f"{'theta (deg)':>12} {'gamma (N)':>10} {'t (N)':>8} {'t_bar (N)':>10}"]
    for row in report["sweep"]:
        lines.append(
            f"{row['theta_deg']:12.1f} {row['gamma']:10.3f} {row['tension_n']:8.3f} "
            f"{row['max_tension_n']:10.3f}"
        )
    return "\n".join(lines)


def format_seed_table(rows: list[dict[str, float | None]]) -> str:
    """Text table of :func:`seed_table`, computed beside the seed's values."""
    lines = [
        f"{'mass (kg)':>9} {'gamma_max (N)':>14} {'seed':>5} {'theta(g=0) (deg)':>17} "
        f"{'seed':>5} {'theta_crash seed':>17}"
    ]
    for r in rows:
        lines.append(
            f"{r['mass_kg']:9.2f} {r['gamma_max_n']:14.3f} {r['seed_gamma_max_n']:5.2f} "
            f"{_fmt(r['theta_at_gamma_zero_deg'], '17.2f')} "
            f"{r['seed_theta_at_gamma_zero_deg']:5.0f} {r['seed_theta_crash_deg']:17.0f}"
        )
    return "\n".join(lines)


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
    """Draw the seed's figures A-C and gamma over theta (matplotlib, no display needed).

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
    home, model = _acts_model(report["system"], report["mass_kg"])
    theta = np.radians(report["theta_at_gamma_max_deg"])
    state = _static_state(model, theta, _azimuths(home))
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
