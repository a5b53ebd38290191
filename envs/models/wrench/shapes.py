"""The tilted symmetric cone: a family of ACTS shapes, and its best capacity margin.

The ACTS paper's configuration study (section "Comparing Designs") sets every cable at
a common angle theta_c from the vertical, at azimuths phi_i (0/120/240 deg). Under a
load acceleration xdd_p the quadrotors feel the apparent gravity ``g - xdd_p`` (paper,
"Effect of Dynamics on Wrench Space"), and gamma, a Euclidean distance, does not change
when the cables, the required wrench and the quadrotors' weights rotate together: the
best shape for an accelerating load is the static best cone turned so that its axis
follows ``xdd_p - g``. This module's family is that cone, tilted:

    u_i = R(tau) [sin(theta_c) cos(phi_i), sin(theta_c) sin(phi_i), cos(theta_c)],

with ``tau = alpha (cos psi, sin psi)`` (rad) the tilt of the cone axis from the
vertical (alpha) towards azimuth psi, and R(tau) the rotation by alpha about the
horizontal axis ``(-sin psi, cos psi, 0)`` (Rodrigues). tau is a 2-vector so the family
is smooth through the untilted cone (alpha = 0, psi undefined).

Bounds (:class:`ShapeBounds`): each cable's angle from the vertical within
``[theta_min, theta_max]`` (away from the vertical, where phi_i and the ACTS Jacobian
are singular, and from the horizontal), and every pair of quadrotors at least
``min_distance`` apart (the paper's theta_min = 35 deg is that bound at l = 1 m).

:func:`best_shape` searches the family for the largest gamma (ACTS paper, eq. (3);
:func:`~multilift.envs.models.wrench.system.packed_point_margins`, the env's compiled
margin) at a given load acceleration: psi along the horizontal acceleration, then a grid
over (theta_c, alpha) refined twice around its best point. Uncoupled point-mass loads
only (the ACTS); angles in rad, lengths in m, gamma in N.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.wrench.system import pack_model, packed_point_margins

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ShapeBounds:
    """Where a shape of the tilted cone family may go.

    Attributes:
        theta_min: Smallest cable angle from the vertical, rad (> 0).
        theta_max: Largest cable angle from the vertical, rad (< pi/2).
        min_distance: Smallest distance between two quadrotors, m.
        max_tilt: Largest tilt alpha of the cone axis, rad.
    """

    theta_min: float
    theta_max: float
    min_distance: float
    max_tilt: float

    def __post_init__(self) -> None:
        if not 0.0 < self.theta_min < self.theta_max < np.pi / 2:
            raise ValueError(f"cable angle bounds need 0 < theta_min < theta_max < 90 deg, got "
                             f"{np.degrees(self.theta_min):.3g}, "
                             f"{np.degrees(self.theta_max):.3g} deg")
        if not self.min_distance >= 0.0:
            raise ValueError(f"min_distance must be >= 0 m, got {self.min_distance}")
        if not 0.0 <= self.max_tilt < np.pi / 2:
            raise ValueError(f"max_tilt must be in [0, 90) deg, got {np.degrees(self.max_tilt)}")


def cone_directions(theta_c: ArrayLike, tilt: ArrayLike, azimuths: ArrayLike) -> FloatArray:
    """Unit cable vectors u (..., m, 3) of tilted cones, load to quadrotor.

    Args:
        theta_c: Cone half-angles (...,), rad.
        tilt: Tilt vectors tau (..., 2), rad (magnitude alpha, direction psi).
        azimuths: Cable azimuths phi_i about the cone axis (m,), rad.
    """
    theta_c = np.asarray(theta_c, dtype=float)[..., None]
    tau = np.asarray(tilt, dtype=float)
    phi = np.asarray(azimuths, dtype=float)
    s = np.sin(theta_c)
    c = np.broadcast_to(np.cos(theta_c), theta_c.shape[:-1] + phi.shape)
    u0 = np.stack([s * np.cos(phi), s * np.sin(phi), c], axis=-1)
    alpha = np.hypot(tau[..., 0], tau[..., 1])
    safe = np.where(alpha > 0.0, alpha, 1.0)
    # Rotation axis k = (-sin psi, cos psi, 0); Rodrigues: u0 cos a + (k x u0) sin a
    # + k (k . u0)(1 - cos a).
    kx, ky = -tau[..., 1] / safe, tau[..., 0] / safe
    k = np.stack([kx, ky, np.zeros_like(kx)], axis=-1)[..., None, :]
    ca, sa = np.cos(alpha)[..., None, None], np.sin(alpha)[..., None, None]
    k_dot_u = np.sum(k * u0, axis=-1, keepdims=True)
    return u0 * ca + np.cross(k, u0) * sa + k * k_dot_u * (1.0 - ca)


def within_bounds(u: ArrayLike, lengths: ArrayLike, bounds: ShapeBounds,
                  tol: float = 1e-9) -> NDArray[np.bool_]:
    """Whether each shape u (..., m, 3) keeps its cable angle and distance bounds.

    Args:
        u: Unit cable vectors (..., m, 3).
        lengths: Cable lengths (m,), m (quadrotor i at ``l_i u_i`` from the load).
        bounds: The bounds.
        tol: Slack on each bound (rad, m).
    """
    u = np.asarray(u, dtype=float)
    theta = np.arccos(np.clip(u[..., 2], -1.0, 1.0))
    ok = np.all((theta >= bounds.theta_min - tol) & (theta <= bounds.theta_max + tol), axis=-1)
    p = np.asarray(lengths, dtype=float)[:, None] * u
    m = u.shape[-2]
    for i in range(m):
        for j in range(i + 1, m):
            gap = np.linalg.norm(p[..., i, :] - p[..., j, :], axis=-1)
            ok &= gap >= bounds.min_distance - tol
    return np.asarray(ok)


@dataclass(frozen=True)
class ShapeFamily:
    """The tilted cones of one ACTS-type model, with their bounds.

    Build with :meth:`from_model`. Attributes are the model's packed constants (for the
    compiled margin), its cable lengths (m,), m, the cone's azimuths (m,), rad, and the
    bounds.
    """

    floats: FloatArray
    ints: NDArray[np.int64]
    lengths: FloatArray
    azimuths: FloatArray
    bounds: ShapeBounds

    @classmethod
    def from_model(cls, model: CableSystemModel, azimuths: ArrayLike,
                   bounds: ShapeBounds) -> ShapeFamily:
        """The family of an uncoupled point-mass cable model, cone azimuths given (rad).

        Raises:
            ValueError: for a rigid load, coupled cables, or azimuths not one per cable.
        """
        if model.d != 3 or model.coupled:
            raise ValueError("the tilted cone family needs a point-mass load on uncoupled "
                             f"cables (one per quadrotor), got d={model.d}, "
                             f"coupled={model.coupled}")
        az = np.asarray(azimuths, dtype=float)
        if az.shape != (model.m,):
            raise ValueError(f"azimuths must have shape ({model.m},), got {az.shape}")
        floats, ints = pack_model(model)
        return cls(floats, ints, model.lengths[np.argsort(model.cable_quad)].astype(float),
                   az, bounds)

    def directions(self, theta_c: ArrayLike, tilt: ArrayLike) -> FloatArray:
        """U (..., m, 3) of cones theta_c (...,) rad tilted by tau (..., 2) rad."""
        return cone_directions(theta_c, tilt, self.azimuths)

    def feasible(self, theta_c: ArrayLike, tilt: ArrayLike) -> NDArray[np.bool_]:
        """Whether each cone (theta_c (...,), tau (..., 2)) keeps the bounds."""
        tau = np.asarray(tilt, dtype=float)
        ok = within_bounds(self.directions(theta_c, tau), self.lengths, self.bounds)
        return ok & (np.hypot(tau[..., 0], tau[..., 1]) <= self.bounds.max_tilt + 1e-12)

    def margins(self, u: ArrayLike, load_acc: ArrayLike,
                quad_acc: ArrayLike | None = None) -> FloatArray:
        """Gamma (k,), N, of shapes u (k, m, 3) at load acceleration (3,), m/s^2 (compiled).

        Args:
            u: Unit cable vectors (k, m, 3).
            load_acc: Load acceleration xdd_p (3,), m/s^2.
            quad_acc: Each shape's quadrotor accelerations (k, n, 3) or (n, 3), m/s^2;
                None: the load's (the shape translates with the load).
        """
        u = np.ascontiguousarray(u, dtype=float)
        acc = np.asarray(load_acc, dtype=float)
        n = int(self.ints[0])
        quads = acc if quad_acc is None else np.asarray(quad_acc, dtype=float)
        quads = np.ascontiguousarray(np.broadcast_to(quads, (u.shape[0], n, 3)))
        out = np.empty(u.shape[0])
        packed_point_margins(self.floats, self.ints, u, acc, quads, out)
        return out

    def margin(self, theta_c: float, tilt: ArrayLike, load_acc: ArrayLike) -> float:
        """Gamma (N) of one cone at load acceleration (3,), m/s^2."""
        return float(self.margins(self.directions(theta_c, tilt)[None], load_acc)[0])

    @cached_property
    def cone_range(self) -> tuple[float, float]:
        """Half-angles (rad) whose untilted cone keeps the bounds, found on a 0.1 deg grid.

        Raises:
            ValueError: when no untilted cone keeps them.
        """
        grid = np.arange(self.bounds.theta_min, self.bounds.theta_max + 1e-12,
                         np.radians(0.1))
        ok = self.feasible(grid, np.zeros((grid.size, 2)))
        if not ok.any():
            raise ValueError("no untilted cone keeps the shape bounds (min_distance too large "
                             "for the cable lengths and theta_max?)")
        return float(grid[ok][0]), float(grid[ok][-1])


def _tilt_vectors(alpha: FloatArray, psi: float) -> FloatArray:
    return np.stack([alpha * np.cos(psi), alpha * np.sin(psi)], axis=-1)


def best_shape(family: ShapeFamily, load_acc: ArrayLike, n_grid: int = 9,
               refinements: int = 2, near: tuple[float, float] | None = None,
               window: float = np.radians(4.0)) -> tuple[float, FloatArray, float]:
    """The cone of the family with the largest gamma at a load acceleration.

    psi follows the horizontal load acceleration (0 when it vanishes); (theta_c, alpha)
    is searched on an ``n_grid`` x ``n_grid`` grid over the cone range and
    ``[0, max_tilt]`` (or, with ``near``, within ``window`` of it), then
    ``refinements`` times on a grid two cells wide around the best point. Shapes outside
    the bounds are skipped.

    Args:
        family: The family and its bounds.
        load_acc: Load acceleration xdd_p (3,), m/s^2.
        n_grid: Points per axis of each grid (>= 3).
        refinements: Finer grids after the first.
        near: ``(theta_c, alpha)`` (rad) to search around (a warm start), or None for
            the whole family.
        window: Half-width (rad) of the first grid around ``near``.

    Returns:
        ``(theta_c, tau, gamma)``: half-angle (rad), tilt (2,) (rad), gamma (N; -inf if
        no grid point keeps the bounds).
    """
    acc = np.asarray(load_acc, dtype=float)
    psi = float(np.arctan2(acc[1], acc[0])) if np.hypot(acc[0], acc[1]) > 1e-9 else 0.0
    lo_c, hi_c = family.cone_range
    lo_a, hi_a = 0.0, family.bounds.max_tilt
    if near is not None:
        lo_c, hi_c = max(near[0] - window, lo_c), min(near[0] + window, hi_c)
        lo_a, hi_a = max(near[1] - window, lo_a), min(near[1] + window, hi_a)
    best = (lo_c, np.zeros(2), -np.inf)
    for _ in range(refinements + 1):
        grid_c, grid_a = np.meshgrid(np.linspace(lo_c, hi_c, n_grid),
                                     np.linspace(lo_a, hi_a, n_grid))
        tc, al = grid_c.ravel(), grid_a.ravel()
        tau = _tilt_vectors(al, psi)
        ok = family.feasible(tc, tau)
        if ok.any():
            gammas = family.margins(family.directions(tc[ok], tau[ok]), acc)
            k = int(np.argmax(gammas))
            if gammas[k] > best[2]:
                best = (float(tc[ok][k]), tau[ok][k], float(gammas[k]))
        step_c, step_a = (hi_c - lo_c) / (n_grid - 1), (hi_a - lo_a) / (n_grid - 1)
        alpha = float(np.hypot(*best[1]))
        lo_c = max(best[0] - step_c, family.cone_range[0])
        hi_c = min(best[0] + step_c, family.cone_range[1])
        lo_a, hi_a = max(alpha - step_a, 0.0), min(alpha + step_a, family.bounds.max_tilt)
    return best
