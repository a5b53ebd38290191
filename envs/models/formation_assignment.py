"""Which agent takes which place of the desired shape: the planning layer above a controller.

A bearing controller (the gradient law, the MPC) is local: from a start whose agents sit
in another order than the desired shape's (a ring's mirrored cyclic order), converging
needs agents to pass each other, which it cannot plan. When the desired shape allows
relabelling (``desired.assignment: free``), the places are assigned from the start
instead: the desired shape is placed on the start (same centroid, same RMS radius, turned
about z: translation, scale and collective yaw leave every bearing unchanged, paper eq. 3)
and the agents are matched to its places by the Hungarian method
(:func:`scipy.optimize.linear_sum_assignment`) on squared distances, over a grid of turns.
The cheapest assignment whose relabelled formation is still infinitesimally bearing rigid
under the (label-fixed) sensing graph and fits the camera cones is kept; the identity,
checked when the model was built, is the fallback.

Numpy and scipy only: nothing here imports MuJoCo.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from multilift.envs.models import bearing as bm
from multilift.envs.models.formation import FormationModel

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Turns of the desired shape about z tried by :func:`assign_places` (5 deg apart).
N_TURNS = 72


def candidate_assignments(start: FloatArray, shape: FloatArray,
                          n_turns: int = N_TURNS) -> list[IntArray]:
    """Assignments of agents to places, cheapest first, one per turn of the shape (deduplicated).

    For each turn theta_k = 2 pi k / n_turns, the shape is centred on the start's centroid,
    scaled to its RMS radius and turned by theta_k about z; the Hungarian method gives
    the assignment that minimises sum_i |p_i - P_perm[i]|^2 (m^2).

    Args:
        start: Agent positions (n, 3), m.
        shape: The desired shape's places (n, 3), m.
        n_turns: Number of turns tried (>= 1).

    Returns:
        Permutations ``perm`` (n,): agent i takes place ``perm[i]``, by increasing cost.
    """
    if n_turns < 1:
        raise ValueError(f"n_turns = {n_turns} must be >= 1")
    s = start - start.mean(axis=0)
    p = shape - shape.mean(axis=0)
    radius_s, radius_p = np.sqrt(np.mean(np.sum(s * s, axis=1))), np.sqrt(
        np.mean(np.sum(p * p, axis=1)))
    p = p * (radius_s / max(radius_p, 1e-12))
    found: dict[tuple[int, ...], float] = {}
    for theta in 2.0 * np.pi * np.arange(n_turns) / n_turns:
        c, sn = np.cos(theta), np.sin(theta)
        turned = p @ np.array([[c, sn, 0.0], [-sn, c, 0.0], [0.0, 0.0, 1.0]])  # Rz(theta) p
        cost = np.sum((s[:, None, :] - turned[None, :, :]) ** 2, axis=-1)
        rows, cols = linear_sum_assignment(cost)
        perm = tuple(int(k) for k in cols[np.argsort(rows)])
        total = float(cost[rows, cols].sum())
        found[perm] = min(total, found.get(perm, np.inf))
    return [np.array(k, dtype=np.int64) for k in sorted(found, key=found.__getitem__)]


def relabelled(model: FormationModel, perm: IntArray,
               face_neighbours: bool) -> FormationModel | None:
    """The model whose agent i is asked for place ``perm[i]``, or None if inadmissible.

    The desired positions become ``P[perm]``; the yaws face the neighbours again
    (``face_neighbours``) or follow their places. Inadmissible: the label-fixed graph does
    not make the relabelled formation bearing rigid, or a desired bearing leaves its cone.
    """
    pos = model.desired_positions[perm]
    yaws = bm.facing_yaws(pos, model.edges) if face_neighbours else model.desired_yaws[perm]
    out = model.with_desired(pos, yaws)
    return None if out.desired_problem() is not None else out


def assign_places(model: FormationModel, start: FloatArray,
                  face_neighbours: bool) -> tuple[FormationModel, IntArray]:
    """The cheapest admissible relabelling of ``model``'s desired shape for a start.

    Args:
        model: The formation as configured (agent i at place i).
        start: The agents' start positions (n, 3), m.
        face_neighbours: Whether the desired yaws face the neighbours
            (``desired.face_neighbours``).

    Returns:
        The relabelled model (its desired positions, yaws and bearings permuted) and the
        permutation ``perm`` (agent i takes place ``perm[i]``); ``model`` itself and the
        identity when no other assignment is admissible.
    """
    start = np.asarray(start, dtype=float)
    if start.shape != model.desired_positions.shape:
        raise ValueError(f"start positions have shape {start.shape}, expected "
                         f"{model.desired_positions.shape} (n agents, 3), m")
    identity = np.arange(model.n, dtype=np.int64)
    for perm in candidate_assignments(start, model.desired_positions):
        if np.array_equal(perm, identity):
            return model, identity
        out = relabelled(model, perm, face_neighbours)
        if out is not None:
            return out, perm
    return model, identity
