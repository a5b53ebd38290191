"""Shared cases of the wrench-analysis tests (on the test path via pytest's pythonpath)."""

from __future__ import annotations

import itertools

import numpy as np
from scipy.spatial import ConvexHull

from multilift.configs.schema import load_system_config
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.wrench import TensionSpace

AZ = np.radians([0.0, 120.0, 240.0])


def acts_model(mass: float = 1.15) -> CableSystemModel:
    return CableSystemModel.from_config(load_system_config("acts", load={"mass": mass}))


def hull_margin(W, tmin, tmax, w) -> float:
    """Independent reference: min over the facets of conv(W {tmin, tmax}^m) of offset - n.w."""
    corners = itertools.product(*zip(tmin, tmax, strict=True))
    hull = ConvexHull(np.array([W @ np.array(c) for c in corners]))
    normals, offsets = hull.equations[:, :-1], hull.equations[:, -1]  # n.x + c <= 0, |n| = 1
    return float(np.min(-(normals @ w + offsets)))


def random_case(rng, d: int, m: int):
    W = rng.normal(size=(d, m))
    tmin = rng.uniform(0.0, 1.0, m)
    tmax = tmin + rng.uniform(0.5, 4.0, m)
    w = W @ (tmin + rng.uniform(-0.4, 1.4, m) * (tmax - tmin))
    assert np.all(tmax > tmin)  # a non-degenerate box, so the zonotope has facets
    return W, tmin, tmax, w


def flycrane_like() -> tuple[CableSystemModel, np.ndarray, np.ndarray]:
    """Three quadrotors, six cables in pairs, a rigid triangular platform (coupled, d = 6)."""
    anchors, quads = [], []
    for k in range(3):
        out = np.array([np.cos(2 * np.pi * k / 3), np.sin(2 * np.pi * k / 3), 0.0])
        tangent = np.array([-out[1], out[0], 0.0])
        mid = 0.23 * out
        anchors += [mid + 0.35 * tangent, mid - 0.35 * tangent]
        quads.append(mid + 0.3 * out + np.array([0.0, 0.0, 2.0]))
    model = CableSystemModel(
        n=3, m=6, d=6, quad_mass=np.full(3, 1.03), max_thrust=np.full(3, 22.0),
        min_thrust=np.zeros(3), cable_quad=np.array([0, 0, 1, 1, 2, 2]),
        anchors=np.array(anchors), lengths=np.full(6, 1.2), load_mass=0.338,
        load_inertia=np.array([0.018, 0.018, 0.036]), gravity=9.81,
    )
    return model, np.array(quads), np.array([0.0, 0.0, 1.0])


def coupled_space_3d(rng) -> tuple[np.ndarray, TensionSpace]:
    """A d = 3 wrench set with one coupled pair (cables 1, 2 on quadrotor 1): curved."""
    u = rng.normal(size=(3, 3))
    u[:, 2] = np.abs(u[:, 2]) + 0.5
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    space = TensionSpace(
        u=u, cable_quad=np.array([0, 1, 1]),
        apparent_weight=np.array([[0.0, 0.0, -10.3], [0.0, 0.0, -10.3]]),
        max_thrust=np.array([18.0, 18.0]), t_min=np.full(3, 0.2),
    )
    return u.T.copy() + 0.3 * rng.normal(size=(3, 3)), space
