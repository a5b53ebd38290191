"""Wrench analysis report of an ACTS-type system (``multilift wrench SYSTEM --mass KG``).

The ACTS paper's configuration study: every cable at a common polar angle theta from
the vertical, at the azimuths of the config's home (0/120/240 deg for ACTS), the
quadrotor mass and f_bar of the config, t_min = 0, and the capacity margin gamma of the
static load over theta; the best theta, the theta above it where gamma falls to zero,
and the heaviest load the team can hold.

Comparison with the paper ("Wrench Analysis - Results"), from :func:`paper_table`:

    mass (kg)              1.15   1.35   1.65   1.85   2.05   2.15
    gamma_bar (N)  paper    3.7    2.8    1.6    1.0    0.5    0.25
                   here    3.68   2.79   1.62   0.97   0.45   0.25
    theta(gamma=0) paper     71     67     58     51     40     34
    (deg)          here    71.5   66.9   58.5   51.2   41.4   34.7

The prototype's values are reproduced with the config's 1.05 kg quadrotors, 18 N
thrust, g = 9.81 m/s^2 and t_min = 0; no other mass or bound was needed. gamma_bar
rounds to the paper's printed value at every load. theta(gamma = 0) is within 0.7 deg
except at 2.05 kg (41.4 deg against 40): for heavy loads the root is sensitive to the
load, about 60 deg/kg at 2.05 kg (21 deg/kg at 1.15 kg), so 23 g more effective load
(a hook, cable mass, a thrust calibration error) gives the paper's 40 deg. A t_min of
up to 1 N changes nothing: at the crossing the limiting facet is t_bar, not t_min. The
paper's gamma_bar is the maximum over all theta (for 2.05 and 2.15 kg it lies below
its theta_min = 35 deg), and its 2.15 kg "ACTS limit" is the limit load with
theta >= 35 deg (2.146 kg here; without that bound the team could hold 2.355 kg with
nearly vertical cables).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from multilift.configs.schema import ACTSHome, load_system_config
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.wrench import (
    best_configuration,
    limit_load,
    margin_from_directions,
    margin_over_theta,
    symmetric_directions,
    zero_margin_angle,
)
from multilift.evaluation.paper_tables import ACTS_THETA_MIN_DEG, ACTS_WRENCH_TABLE

DEFAULT_THETAS_DEG: tuple[float, ...] = tuple(float(x) for x in np.arange(1.0, 90.0, 1.0))


def acts_home_and_model(system: str, mass: float | None) -> tuple[ACTSHome, CableSystemModel]:
    """Home (cable angles) and model of an ACTS-type system, load mass overridden."""
    cfg = (
        load_system_config(system)
        if mass is None
        else load_system_config(system, load={"mass": mass})
    )
    if not isinstance(cfg.home, ACTSHome):
        raise ValueError(f"wrench report needs an ACTS-type system (cable angles), got {system!r}")
    return cfg.home, CableSystemModel.from_config(cfg)


def home_azimuths(home: ACTSHome) -> np.ndarray:
    """Cable azimuths (rad) of an ACTS home."""
    return np.radians([phi for phi, _ in home.cable_angles_deg])


def symmetric_static_state(
    model: CableSystemModel, theta: float, azimuths: np.ndarray
) -> dict[str, Any]:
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
    theta_min_deg: float = ACTS_THETA_MIN_DEG,
) -> dict[str, Any]:
    """Capacity margin of the symmetric configuration over theta, as a JSON-ready dict.

    Args:
        system: Name of a shipped ACTS-type config (``acts``).
        mass: Load mass (kg); None keeps the config's.
        thetas_deg: Polar angles of the sweep (deg); their range bounds the searches.
        t_min: Lower tension bound (N).
        theta_min_deg: Smallest usable theta (deg, the paper's collision bound) for
            ``limit_load_kg``.

    Returns:
        ``system``, ``mass_kg``, ``quadrotor_mass_kg``, ``max_thrust_n``, ``t_min_n``,
        ``azimuths_deg``; ``sweep`` (list of ``{"theta_deg", "gamma", "tension_n",
        "max_tension_n"}``, gamma in N); ``gamma_max`` (N), ``theta_at_gamma_max_deg``,
        ``theta_at_gamma_zero_deg`` (None if gamma never falls to zero above the best
        theta); ``home`` (``theta_deg`` list and ``gamma`` at the config's home);
        ``theta_min_deg``, ``limit_load_kg`` (theta >= theta_min) and
        ``limit_load_any_theta_kg``; ``paper`` (the paper's table row for this mass, or
        None).

    Raises:
        ValueError: if the system is not ACTS-type (its home gives no cable angles).
    """
    home, model = acts_home_and_model(system, mass)
    azimuths = home_azimuths(home)
    thetas = np.radians(np.asarray(thetas_deg, dtype=float))
    bounds = (float(thetas.min()), float(thetas.max()))
    gammas = margin_over_theta(model, thetas, azimuths, t_min=t_min)
    theta_best, gamma_max = best_configuration(model, bounds, azimuths, t_min=t_min)
    theta_zero = zero_margin_angle(model, bounds, azimuths, t_min=t_min)
    sweep = []
    for theta, gamma in zip(thetas, gammas, strict=True):
        state = symmetric_static_state(model, theta, azimuths)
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
        "paper": next(
            (row for row in _paper_rows() if np.isclose(row["mass_kg"], model.load_mass)), None
        ),
    }


def _paper_rows() -> list[dict[str, float]]:
    return [
        {"mass_kg": m, "gamma_max_n": g, "theta_at_gamma_zero_deg": z, "theta_crash_deg": c}
        for m, g, z, c in ACTS_WRENCH_TABLE
    ]


def paper_table(system: str = "acts", t_min: float = 0.0) -> list[dict[str, float | None]]:
    """The paper's wrench-analysis table recomputed, beside the paper's values.

    Returns:
        One row per load of the paper: ``mass_kg``, ``gamma_max_n``, ``theta_at_gamma_max_deg``,
        ``theta_at_gamma_zero_deg`` (computed), ``paper_gamma_max_n``,
        ``paper_theta_at_gamma_zero_deg``, ``paper_theta_crash_deg`` (the paper's).
    """
    rows: list[dict[str, float | None]] = []
    for paper in _paper_rows():
        home, model = acts_home_and_model(system, paper["mass_kg"])
        azimuths = home_azimuths(home)
        theta_best, gamma_max = best_configuration(model, azimuths=azimuths, t_min=t_min)
        theta_zero = zero_margin_angle(model, azimuths=azimuths, t_min=t_min)
        rows.append(
            {
                "mass_kg": paper["mass_kg"],
                "gamma_max_n": gamma_max,
                "theta_at_gamma_max_deg": float(np.degrees(theta_best)),
                "theta_at_gamma_zero_deg": None
                if theta_zero is None
                else float(np.degrees(theta_zero)),
                "paper_gamma_max_n": paper["gamma_max_n"],
                "paper_theta_at_gamma_zero_deg": paper["theta_at_gamma_zero_deg"],
                "paper_theta_crash_deg": paper["theta_crash_deg"],
            }
        )
    return rows
