"""Maps of the capacity margin over configurations, payloads and accelerations.

The ACTS paper's configuration study: every cable at a common polar angle theta from the
vertical (azimuths evenly spaced, 0/120/240 deg for three cables), and gamma as a
function of theta, of the load mass and of the load acceleration ("Effect of Dynamics
on Wrench Space"). Angles are in radians, masses in kg, gamma in N.

Only uncoupled systems have such a symmetric family (with coupled quadrotors both
cables of a pair must reach one point), so these functions reject coupled models.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq, minimize_scalar

from multilift.configs.schema import SystemConfig
from multilift.envs.models.cable_system import CableSystemModel, FloatArray
from multilift.envs.models.wrench.system import margin_from_directions

#: Search range of the polar angle (rad): 0.5 to 89.5 deg.
DEFAULT_THETA_BOUNDS = (float(np.radians(0.5)), float(np.radians(89.5)))


def symmetric_directions(theta: float | ArrayLike, azimuths: ArrayLike) -> FloatArray:
    """Unit cable vectors from polar and azimuth angles (ACTS paper, ``theta_i``, ``phi_i``).

    Args:
        theta: Polar angle from the vertical, rad: common to all cables, or one per cable.
        azimuths: Azimuth phi_j of each cable (m,), rad.

    Returns:
        u (m, 3), pointing from the load up to the quadrotors.
    """
    phi = np.asarray(azimuths, dtype=float)
    theta = np.broadcast_to(np.asarray(theta, dtype=float), phi.shape)
    s = np.sin(theta)
    return np.stack([s * np.cos(phi), s * np.sin(phi), np.cos(theta)], axis=1)


def _azimuths(model: CableSystemModel, azimuths: ArrayLike | None) -> FloatArray:
    if model.coupled:
        raise ValueError("symmetric configuration maps need an uncoupled system")
    if azimuths is None:
        return 2.0 * np.pi * np.arange(model.m) / model.m
    return np.asarray(azimuths, dtype=float)


def symmetric_margin(
    model: CableSystemModel,
    theta: float,
    azimuths: ArrayLike | None = None,
    **kwargs: Any,
) -> float:
    """Capacity margin gamma (N) of the symmetric configuration at polar angle theta (rad).

    Args:
        model: An uncoupled cable system.
        theta: Common polar angle from the vertical, rad.
        azimuths: Cable azimuths (m,), rad; default evenly spaced from 0.
        **kwargs: Passed to :func:`margin_from_directions` (``load_acc``,
            ``external_wrench``, ``t_min``, ``quad_acc``, ``char_length``, ...).
    """
    u = symmetric_directions(theta, _azimuths(model, azimuths))
    return margin_from_directions(model, u, **kwargs)


def margin_over_theta(
    model: CableSystemModel, thetas: ArrayLike, azimuths: ArrayLike | None = None, **kwargs: Any
) -> FloatArray:
    """Capacity margin (N) of the symmetric configuration at each polar angle (rad)."""
    return np.array([symmetric_margin(model, th, azimuths, **kwargs) for th in np.ravel(thetas)])


def margin_over_mass(
    model: CableSystemModel,
    masses: ArrayLike,
    theta: float,
    azimuths: ArrayLike | None = None,
    **kwargs: Any,
) -> FloatArray:
    """Capacity margin (N) at polar angle theta (rad) for each load mass in ``masses`` (kg)."""
    return np.array(
        [
            symmetric_margin(replace(model, load_mass=float(mp)), theta, azimuths, **kwargs)
            for mp in np.ravel(masses)
        ]
    )


def margin_over_acceleration(
    model: CableSystemModel,
    accelerations: ArrayLike,
    theta: float,
    azimuths: ArrayLike | None = None,
    **kwargs: Any,
) -> FloatArray:
    """Capacity margin (N) at polar angle theta for each load acceleration (k, 3), m/s^2.

    The quadrotors accelerate with the load (the formation translates at fixed cable
    angles), which also changes their tension limits (paper, "Effect of Dynamics").
    """
    accs = np.atleast_2d(np.asarray(accelerations, dtype=float))
    return np.array([symmetric_margin(model, theta, azimuths, load_acc=a, **kwargs) for a in accs])


def best_configuration(
    model: CableSystemModel,
    theta_bounds: tuple[float, float] = DEFAULT_THETA_BOUNDS,
    azimuths: ArrayLike | None = None,
    n_grid: int = 90,
    **kwargs: Any,
) -> tuple[float, float]:
    """Polar angle maximising gamma, and that gamma.

    A grid over ``theta_bounds`` locates the peak; a bounded scalar search refines it
    within the neighbouring grid cells (gamma is continuous but has kinks where the
    limiting facet changes, so no derivative is used).

    Args:
        model: An uncoupled cable system.
        theta_bounds: Search range of theta, rad.
        azimuths: Cable azimuths (m,), rad.
        n_grid: Grid points of the coarse search.
        **kwargs: Passed to :func:`symmetric_margin`.

    Returns:
        ``(theta_best, gamma_max)`` in rad and N.
    """
    grid = np.linspace(*theta_bounds, n_grid)
    values = margin_over_theta(model, grid, azimuths, **kwargs)
    k = int(np.argmax(values))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, n_grid - 1)]
    res = minimize_scalar(
        lambda th: -symmetric_margin(model, th, azimuths, **kwargs),
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 1e-8},
    )
    if -res.fun >= values[k]:
        return float(res.x), float(-res.fun)
    return float(grid[k]), float(values[k])


def zero_margin_angle(
    model: CableSystemModel,
    theta_bounds: tuple[float, float] = DEFAULT_THETA_BOUNDS,
    azimuths: ArrayLike | None = None,
    **kwargs: Any,
) -> float | None:
    """Polar angle (rad) above the best one where gamma falls to zero (the paper's theta(gamma=0)).

    Root of gamma(theta) between the best configuration and the upper bound, by Brent's
    method. Returns None when gamma is negative everywhere or never crosses zero.
    """
    theta_best, gamma_best = best_configuration(model, theta_bounds, azimuths, **kwargs)
    top = theta_bounds[1]
    gamma_top = symmetric_margin(model, top, azimuths, **kwargs)
    if gamma_best < 0 or gamma_top >= 0:
        return None
    return float(
        brentq(
            lambda th: symmetric_margin(model, th, azimuths, **kwargs), theta_best, top, xtol=1e-10
        )
    )


def limit_load(
    model: CableSystemModel,
    theta_bounds: tuple[float, float] = DEFAULT_THETA_BOUNDS,
    azimuths: ArrayLike | None = None,
    **kwargs: Any,
) -> float:
    """Largest load mass (kg) some symmetric configuration in ``theta_bounds`` can hold.

    The root in m_p of ``max_theta gamma(theta; m_p)``, which decreases with the mass;
    0 if the team cannot hold even a vanishing load.
    """

    def gamma_max(mass: float) -> float:
        return best_configuration(replace(model, load_mass=mass), theta_bounds, azimuths, **kwargs)[
            1
        ]

    light = 1e-6
    if gamma_max(light) < 0:
        return 0.0
    heavy = max(model.load_mass, 1.0)
    for _ in range(64):
        if gamma_max(heavy) < 0:
            return float(brentq(gamma_max, light, heavy, xtol=1e-6))
        heavy *= 2.0
    raise ValueError("no load is too heavy for this team: is gravity positive?")


def symmetric_theta_at_zero_margin(
    system: SystemConfig | CableSystemModel, t_min: float = 0.0
) -> float | None:
    """The paper's theta(gamma = 0) of a system, in degrees (for tables and experiments).

    Args:
        system: A system config or model (uncoupled), with its load mass.
        t_min: Lower tension bound, N.

    Returns:
        The polar angle (deg) above the best one where gamma falls to zero, or None.
    """
    model = system if isinstance(system, CableSystemModel) else CableSystemModel.from_config(system)
    theta = zero_margin_angle(model, t_min=t_min)
    return None if theta is None else float(np.degrees(theta))
