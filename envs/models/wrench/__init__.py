"""Wrench analysis: capacity margin, whole-system margin, singularities (ACTS paper).

numpy over numba-compiled cores (cvxpy only for the support-function method's descent,
imported lazily); never MuJoCo. The compiled cores are the functions the env's compiled
step calls (``compute_capacity_margin=True``): one implementation for both.

The available wrench set (ACTS paper eq. (3)) is ``A = {W t : t in T}``, with W (d, m)
from :meth:`CableSystemModel.wrench_matrix` and T the tension space of
:mod:`multilift.envs.models.wrench.tension_space`. The load is held when the required wrench
``w = m_p (xdd_p - g) - w_e`` (:meth:`CableSystemModel.required_wrench`) lies in A. The
capacity margin gamma says by how much:

- uncoupled tensions (T a box): A is a zonotope and gamma is computed exactly by
  hyperplane shifting (:func:`capacity_margin`);
- coupled tensions: A is convex but curved; gamma is exact in closed form when W is
  square (:func:`square_margin`), and comes from its support function otherwise
  (:func:`support_margin`).

Units: N for forces and gamma; for d = 6, N m for moments unless ``char_length`` is
given, which divides moments by a length L (m) so that gamma is in N throughout.

This module is the public entry point; the implementation is split into
:mod:`~multilift.envs.models.wrench.zonotope` (hyperplane shifting),
:mod:`~multilift.envs.models.wrench.tension_space` (thrust and tension spaces (1), (2)),
:mod:`~multilift.envs.models.wrench.coupled` (support-function method),
:mod:`~multilift.envs.models.wrench.square` (exact method for square W, coupled or not),
:mod:`~multilift.envs.models.wrench.socp` (cvxpy's SOCPs: the descent, T without interior),
:mod:`~multilift.envs.models.wrench.system` (whole-system margin) and
:mod:`~multilift.envs.models.wrench.maps` (sweeps over theta, mass, acceleration).
Singularity detection lives here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from multilift.envs.models.cable_system import FloatArray
from multilift.envs.models.wrench.coupled import (
    support_gap,
    support_margin,
    weakest_direction,
    wrench_set_distance,
)
from multilift.envs.models.wrench.maps import (
    best_configuration,
    limit_load,
    margin_over_acceleration,
    margin_over_mass,
    margin_over_theta,
    symmetric_directions,
    symmetric_margin,
    symmetric_theta_at_zero_margin,
    zero_margin_angle,
)
from multilift.envs.models.wrench.square import square_margin
from multilift.envs.models.wrench.system import margin_from_directions, system_capacity_margin
from multilift.envs.models.wrench.tension_space import (
    TensionSpace,
    thrust_interval,
    thrust_magnitudes,
    thrust_space,
)
from multilift.envs.models.wrench.zonotope import capacity_margin, facet_normals, weight_moments

__all__ = [
    "SingularityReport",
    "TensionSpace",
    "best_configuration",
    "capacity_margin",
    "facet_normals",
    "limit_load",
    "margin_from_directions",
    "margin_over_acceleration",
    "margin_over_mass",
    "margin_over_theta",
    "singularity",
    "square_margin",
    "support_gap",
    "support_margin",
    "symmetric_directions",
    "symmetric_margin",
    "symmetric_theta_at_zero_margin",
    "system_capacity_margin",
    "thrust_interval",
    "thrust_magnitudes",
    "thrust_space",
    "weakest_direction",
    "weight_moments",
    "wrench_set_distance",
    "zero_margin_angle",
]


@dataclass(frozen=True)
class SingularityReport:
    """Singularity analysis of a cable configuration (ACTS paper, "Singular Configurations").

    Attributes:
        d: Wrench dimension.
        rank: Numerical rank of W.
        singular: ``rank < d``: some wrench cannot be produced (W is rank deficient).
        concurrent: All cable lines pass through one point (for a rigid load: no moment
            about it can be produced; for a point mass always true, at the load).
        coplanar: All cable lines lie in one plane (no force normal to it).
        parallel: All cable lines are parallel.
        sigma_min: Smallest of the d largest singular values of W (0 if m < d).
        condition_number: ``sigma_max / sigma_min`` (inf when singular).
    """

    d: int
    rank: int
    singular: bool
    concurrent: bool
    coplanar: bool
    parallel: bool
    sigma_min: float
    condition_number: float


def _cable_lines(
    u_or_W: FloatArray, anchors: ArrayLike | None
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Wrench matrix, unit directions (m, 3) and one point per cable line (m, 3)."""
    if anchors is not None:
        u = u_or_W / np.linalg.norm(u_or_W, axis=1, keepdims=True)
        points = np.asarray(anchors, dtype=float)
        return np.vstack([u.T, np.cross(points, u).T]), u, points
    W = u_or_W
    if W.shape[0] not in (3, 6):
        raise ValueError(f"W must have 3 or 6 rows, got shape {W.shape}")
    force = W[:3].T
    size = np.linalg.norm(force, axis=1, keepdims=True)
    if W.shape[0] == 3:
        return W, force / size, np.zeros_like(force)
    # Pluecker coordinates (u, b x u): the point u x (b x u) / |u|^2 lies on the line.
    return W, force / size, np.cross(force, W[3:].T) / size**2


def singularity(
    u_or_W: ArrayLike,
    anchors: ArrayLike | None = None,
    *,
    char_length: float | None = None,
    tol: float = 1e-9,
) -> SingularityReport:
    """Detect the singular configurations of the ACTS paper: rank, concurrency, coplanarity.

    Args:
        u_or_W: Either a wrench matrix W (d, m), d = 3 (point mass: lines through the
            load centre) or 6 (lines read from W's Pluecker columns ``[u; b x u]``), or,
            with ``anchors``, unit cable vectors u (m, 3) of a rigid load (d = 6).
        anchors: Cable anchors b_j (m, 3), m, relative to the load centre (world frame).
        char_length: Length L (m) dividing moment rows before the singular values.
        tol: Relative tolerance of the rank and geometric tests.

    Returns:
        A :class:`SingularityReport`.
    """
    W, u, points = _cable_lines(np.asarray(u_or_W, dtype=float), anchors)
    d, m = W.shape
    Ws, _ = weight_moments(W, np.zeros(d), char_length if d == 6 else None)
    sv = np.linalg.svd(Ws, compute_uv=False)
    rank = int(np.sum(sv > tol * sv[0]))
    sigma_min = float(sv[d - 1]) if m >= d else 0.0
    spread = points - points.mean(axis=0)
    length = max(float(np.linalg.norm(spread, axis=1).max()), 1.0)
    # Lines p_j + s u_j meet at x iff (I - u_j u_j^T)(x - p_j) = 0 for all j.
    proj = np.eye(3) - u[:, :, None] * u[:, None, :]
    x = np.linalg.lstsq(proj.sum(axis=0), np.einsum("jab,jb->a", proj, points), rcond=None)[0]
    miss = np.linalg.norm(np.einsum("jab,jb->ja", proj, x - points), axis=1)
    geometry = np.linalg.svd(np.vstack([u, spread / length]), compute_uv=False)
    return SingularityReport(
        d=d,
        rank=rank,
        singular=rank < d,
        concurrent=bool(miss.max() <= tol * length),
        coplanar=bool(geometry[2] <= tol * geometry[0]),
        parallel=bool(np.linalg.svd(u, compute_uv=False)[1] <= tol * np.sqrt(m)),
        sigma_min=sigma_min,
        condition_number=float(sv[0] / sigma_min) if rank == d else float("inf"),
    )
