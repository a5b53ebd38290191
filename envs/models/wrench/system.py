"""Capacity margin of a whole system state (ACTS paper, eqs. (1)-(3)).

Builds the wrench matrix, the tension space and the required wrench of a
:class:`CableSystemModel` in a given configuration, and dispatches: uncoupled tensions
to the exact zonotope method, coupled ones with an invertible square W (m = d, e.g.
Fly-Crane) to the exact square method, other coupled ones to the support-function
method. Re-exported by :mod:`multilift.envs.models.wrench`.

The dispatch and everything but the support-function method are compiled
(:func:`margin_core`); :func:`pack_model` and :func:`packed_margin` give the env's compiled
step the same computation from a state row, with no Python per step.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from multilift.envs.models import JIT as _JIT
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.wrench.coupled import support_margin
from multilift.envs.models.wrench.square import OK, space_arrays, square_margin_core
from multilift.envs.models.wrench.tension_space import TensionSpace, apparent_weights
from multilift.envs.models.wrench.zonotope import (
    column_subsets,
    weight_moments,
    zonotope_margin,
)

#: Status of :func:`margin_core` when it leaves gamma to the support-function method
#: (coupled tensions with a non-square or singular W; gamma is then NaN).
NEEDS_SUPPORT = 3


@nb.njit(**_JIT)
def margin_core(W: np.ndarray, w: np.ndarray, u: np.ndarray, cable_quad: np.ndarray,
                singles: np.ndarray, pairs: np.ndarray, weight: np.ndarray, fbar: np.ndarray,
                t_min: np.ndarray, subsets: np.ndarray) -> tuple[float, int]:
    """``(gamma, status)`` of ``A = W(T)`` and the required wrench w (compiled dispatch).

    Uncoupled: hyperplane shifting over the box of T (-inf if the box is empty); coupled
    with a square W: :func:`~multilift.envs.models.wrench.square.square_margin_core`;
    otherwise status :data:`NEEDS_SUPPORT` (gamma NaN).
    """
    d, m = W.shape
    if pairs.shape[0] > 0:
        if d == m:
            gamma, status = square_margin_core(W, w, u, cable_quad, singles, pairs, weight,
                                               fbar, t_min)
            if status == OK:
                return gamma, OK
        return np.nan, NEEDS_SUPPORT
    lo, hi = np.empty(m), np.empty(m)
    for j in range(m):
        i = cable_quad[j]
        ua = u[j, 0] * weight[i, 0] + u[j, 1] * weight[i, 1] + u[j, 2] * weight[i, 2]
        aa = weight[i, 0] ** 2 + weight[i, 1] ** 2 + weight[i, 2] ** 2
        disc = ua * ua - aa + fbar[i] * fbar[i]
        if not disc >= 0.0:  # this quadrotor cannot hold itself: T is empty
            return -np.inf, OK
        lo[j], hi[j] = max(t_min[j], ua - np.sqrt(disc)), ua + np.sqrt(disc)
        if not lo[j] <= hi[j]:
            return -np.inf, OK
    return zonotope_margin(W, lo, hi, w, subsets), OK


def pack_model(model: CableSystemModel) -> tuple[np.ndarray, np.ndarray]:
    """A model's constants for :func:`packed_margin`: floats and ints (C-contiguous).

    floats: ``load_mass, gravity, quad_mass (n), max_thrust (n), anchors (m, 3)``; ints:
    ``n, m, d, cable_quad (m), #singles, singles, #pairs, pairs (p, 2), #subsets,
    subsets (s, d-1)``.
    """
    space = TensionSpace(np.zeros((model.m, 3)), model.cable_quad, np.zeros((model.n, 3)),
                         model.max_thrust.astype(float), np.zeros(model.m))
    subsets = column_subsets(model.m, model.d)
    floats = np.concatenate([[model.load_mass, model.gravity], model.quad_mass,
                             model.max_thrust, np.ravel(model.anchors)]).astype(float)
    ints = np.concatenate([[model.n, model.m, model.d], model.cable_quad,
                           [len(space.singles)], space.singles, [len(space.pairs)],
                           np.ravel(space.pairs), [len(subsets)], np.ravel(subsets)])
    return np.ascontiguousarray(floats), np.ascontiguousarray(ints, dtype=np.int64)


@nb.njit(**_JIT)
def _packed_indices(ints: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The index arrays of a packed model's ints (:func:`pack_model`).

    Returns:
        Each cable's quadrotor (m,), the single cables, the cable pairs (p, 2) and the
        column subsets (s, d - 1).
    """
    m, d = ints[1], ints[2]
    cable_quad = ints[3: 3 + m]
    o = 3 + m
    singles = ints[o + 1: o + 1 + ints[o]]
    o += 1 + ints[o]
    pairs = ints[o + 1: o + 1 + 2 * ints[o]].reshape((ints[o], 2))
    o += 1 + 2 * ints[o]
    subsets = ints[o + 1: o + 1 + ints[o] * (d - 1)].reshape((ints[o], d - 1))
    return cable_quad, singles, pairs, subsets


@nb.njit(**_JIT)
def packed_margin(floats: np.ndarray, ints: np.ndarray, quad_pos: np.ndarray,
                  load_pos: np.ndarray, load_rot: np.ndarray, load_acc: np.ndarray) -> float:
    """:func:`system_capacity_margin` of a packed model (:func:`pack_model`), compiled.

    Zero external wrench, ``t_min = 0``, quadrotors accelerating with the load; the load
    rotation is used for d = 6 only. NaN where the support-function method is needed.
    """
    n, m, d = ints[0], ints[1], ints[2]
    cable_quad, singles, pairs, subsets = _packed_indices(ints)
    load_mass, gravity = floats[0], floats[1]
    quad_mass, fbar = floats[2: 2 + n], floats[2 + n: 2 + 2 * n]
    anchors = floats[2 + 2 * n: 2 + 2 * n + 3 * m].reshape((m, 3))
    u = np.empty((m, 3))
    W = np.empty((d, m))
    for j in range(m):
        b = np.empty(3)
        for c in range(3):
            b[c] = anchors[j, c]
            if d == 6:
                b[c] = (load_rot[c, 0] * anchors[j, 0] + load_rot[c, 1] * anchors[j, 1]
                        + load_rot[c, 2] * anchors[j, 2])
        for c in range(3):
            u[j, c] = quad_pos[cable_quad[j], c] - (load_pos[c] + b[c])
        size = np.sqrt(u[j, 0] ** 2 + u[j, 1] ** 2 + u[j, 2] ** 2)
        for c in range(3):
            u[j, c] /= size
            W[c, j] = u[j, c]
        if d == 6:
            W[3, j] = b[1] * u[j, 2] - b[2] * u[j, 1]
            W[4, j] = b[2] * u[j, 0] - b[0] * u[j, 2]
            W[5, j] = b[0] * u[j, 1] - b[1] * u[j, 0]
    acc = np.empty((n, 3))
    for i in range(n):
        acc[i] = load_acc
    return _accelerated_margin(W, u, load_mass, gravity, quad_mass, fbar, cable_quad, singles,
                               pairs, subsets, load_acc, acc)


@nb.njit(**_JIT)
def _accelerated_margin(W: np.ndarray, u: np.ndarray, load_mass: float, gravity: float,
                        quad_mass: np.ndarray, fbar: np.ndarray, cable_quad: np.ndarray,
                        singles: np.ndarray, pairs: np.ndarray, subsets: np.ndarray,
                        load_acc: np.ndarray, quad_acc: np.ndarray) -> float:
    """Capacity margin of W and u for the required wrench ``m_p (load_acc - g)``.

    Each quadrotor i at its own acceleration ``quad_acc[i]`` (n, 3), m/s^2: its
    apparent weight ``m_i (g - xdd_i)`` sets its cables' tension bounds. Zero external
    wrench (its moment rows zero for d = 6), ``t_min = 0``.
    """
    d, m = W.shape
    n = quad_mass.shape[0]
    w = np.zeros(d)
    w[0] = load_mass * (load_acc[0] - 0.0)
    w[1] = load_mass * (load_acc[1] - 0.0)
    w[2] = load_mass * (load_acc[2] - (-gravity))
    weight = np.empty((n, 3))
    apparent_weights(quad_mass, gravity, quad_acc, weight)
    gamma, _ = margin_core(W, w, u, cable_quad, singles, pairs, weight, fbar, np.zeros(m),
                           subsets)
    return gamma


@nb.njit(**_JIT)
def packed_point_margins(floats: np.ndarray, ints: np.ndarray, u: np.ndarray,
                         load_acc: np.ndarray, quad_acc: np.ndarray, out: np.ndarray) -> None:
    """:func:`packed_margin` of a point-mass load for k candidate shapes, compiled.

    ACTS paper, eq. (3) and "Effect of Dynamics on Wrench Space", with each quadrotor's
    own acceleration (its dynamics ``f_i v_i + m_i g - t_i u_i = m_i xdd_i``, DKM2
    ``xdd_i = xdd_p + l_i uddot_i``): gamma of each shape's available wrench set and the
    required wrench ``m_p (load_acc - g)``, ``t_min = 0``.

    Args:
        floats: From :func:`pack_model` of a point-mass model (d = 3).
        ints: From :func:`pack_model`.
        u: Unit cable vectors of each candidate (k, m, 3), load to quadrotor.
        load_acc: Load acceleration (3,), m/s^2.
        quad_acc: Each candidate's quadrotor accelerations (k, n, 3), m/s^2 (the load's
            for a formation that translates with it).
        out: gamma of each candidate (k,), N (written).
    """
    n, m = ints[0], ints[1]
    cable_quad, singles, pairs, subsets = _packed_indices(ints)
    quad_mass, fbar = floats[2: 2 + n], floats[2 + n: 2 + 2 * n]
    W = np.empty((3, m))
    for k in range(u.shape[0]):
        for j in range(m):
            for c in range(3):
                W[c, j] = u[k, j, c]
        out[k] = _accelerated_margin(W, u[k], floats[0], floats[1], quad_mass, fbar,
                                     cable_quad, singles, pairs, subsets, load_acc, quad_acc[k])


def margin_from_directions(
    model: CableSystemModel,
    u: ArrayLike,
    load_rot: ArrayLike | None = None,
    load_acc: ArrayLike | None = None,
    external_wrench: ArrayLike | None = None,
    t_min: float | ArrayLike = 0.0,
    *,
    load_ang_acc: ArrayLike | None = None,
    quad_acc: ArrayLike | None = None,
    char_length: float | None = None,
) -> float:
    """Capacity margin of ``model`` with given unit cable vectors u (m, 3).

    Same as :func:`system_capacity_margin` (see it for the arguments), for callers that
    already have the cable directions (sweeps over configurations).
    """
    u = np.asarray(u, dtype=float)
    acc = np.zeros(3) if load_acc is None else np.asarray(load_acc, dtype=float)
    space = TensionSpace.from_model(model, u, t_min, acc if quad_acc is None else quad_acc)
    W, w = weight_moments(model.wrench_matrix(u, load_rot),
                          model.required_wrench(acc, external_wrench, load_ang_acc), char_length)
    args = space_arrays(W, w, space)
    gamma, status = margin_core(*args, column_subsets(model.m, model.d))
    if status == NEEDS_SUPPORT:
        return support_margin(W, space, w)
    return float(gamma)


def system_capacity_margin(
    model: CableSystemModel,
    quad_pos: ArrayLike,
    load_pos: ArrayLike,
    load_rot: ArrayLike | None = None,
    load_acc: ArrayLike | None = None,
    external_wrench: ArrayLike | None = None,
    t_min: float | ArrayLike = 0.0,
    *,
    load_ang_acc: ArrayLike | None = None,
    quad_acc: ArrayLike | None = None,
    char_length: float | None = None,
) -> float:
    """Capacity margin gamma of a whole system state (ACTS paper, eqs. (1)-(3)).

    Builds W from the geometry, the tension space from the thrust limits (paper: t_bar
    from ``f_bar``, or the coupled quadratic constraint), and the required wrench
    ``m_p (xdd_p - g) - w_e`` ("effect of dynamics"). Uncoupled systems use the exact
    zonotope method (:func:`capacity_margin`, tens of microseconds); coupled ones with
    m = d the exact :func:`square_margin` (under a millisecond inside the set), other
    coupled ones the support-function method (:func:`support_margin`, tens of
    milliseconds). All agree inside the set; outside, the coupled value is minus the
    Euclidean distance (a convex program, milliseconds) where the zonotope method gives
    minus the largest facet violation.

    Args:
        model: The cable system.
        quad_pos: Quadrotor positions (n, 3), m.
        load_pos: Load position (3,), m.
        load_rot: Load rotation matrix (3, 3) for rigid loads; None for identity.
        load_acc: Load acceleration xdd_p (3,), m/s^2; None for statics.
        external_wrench: External wrench w_e on the load (d,), N (and N m).
        t_min: Lower tension bound (scalar or (m,)), N (the paper's t_min > 0 option).
        load_ang_acc: Angular acceleration of a rigid load (3,), rad/s^2.
        quad_acc: Quadrotor accelerations (n, 3) or (3,), m/s^2. Default: the load's,
            i.e. the formation translates with the load at fixed cable angles.
        char_length: For d = 6, length L (m) dividing moments so that gamma is in N.

    Returns:
        gamma, N (or N and N m); -inf when no tension satisfies the thrust limits.
    """
    u = model.cable_directions(np.asarray(quad_pos, float), np.asarray(load_pos, float), load_rot)
    return margin_from_directions(
        model,
        u,
        load_rot,
        load_acc,
        external_wrench,
        t_min,
        load_ang_acc=load_ang_acc,
        quad_acc=quad_acc,
        char_length=char_length,
    )
