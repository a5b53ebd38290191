"""Capacity margin of a whole system state (ACTS seed, eqs. (1)-(3)).

Builds the wrench matrix, the tension space and the required wrench of a
:class:`CableSystemModel` in a given configuration, and dispatches: uncoupled tensions
to the exact zonotope method, coupled ones with an invertible square W (m = d, e.g.
Fly-Crane) to the exact square method, other coupled ones to the support-function
method. Re-exported by :mod:`multilift.envs.models.wrench`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.wrench.coupled import support_margin
from multilift.envs.models.wrench.square import square_margin
from multilift.envs.models.wrench.tension_space import TensionSpace
from multilift.envs.models.wrench.zonotope import capacity_margin

_MAX_CONDITION = 1e10  # beyond this W counts as singular for the square method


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
    W = model.wrench_matrix(u, load_rot)
    w = model.required_wrench(acc, external_wrench, load_ang_acc)
    if space.coupled:
        if W.shape[0] == W.shape[1] and np.linalg.cond(W) < _MAX_CONDITION:
            return square_margin(W, space, w, char_length=char_length)
        return support_margin(W, space, w, char_length=char_length)
    low, high = space.box()
    if not np.all(low <= high):  # some quadrotor cannot hold itself: T is empty
        return -np.inf
    return capacity_margin(W, low, high, w, char_length=char_length)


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
    """Capacity margin gamma of a whole system state (ACTS seed, eqs. (1)-(3)).

    Builds W from the geometry, the tension space from the thrust limits (seed: t_bar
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
        t_min: Lower tension bound (scalar or (m,)), N (the seed's t_min > 0 option).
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
