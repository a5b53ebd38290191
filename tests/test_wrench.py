"""Wrench analysis: capacity margin, tension spaces, coupled margin, singularities, maps."""

from __future__ import annotations

import itertools
import json
from dataclasses import replace

import cvxpy as cp
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog, lsq_linear
from scipy.spatial import ConvexHull

from multilift.envs.config import load_system_config
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.wrench import (
    TensionSpace,
    best_configuration,
    capacity_margin,
    limit_load,
    margin_over_acceleration,
    margin_over_mass,
    margin_over_theta,
    singularity,
    square_margin,
    support_gap,
    support_margin,
    symmetric_directions,
    symmetric_margin,
    symmetric_theta_at_zero_margin,
    system_capacity_margin,
    thrust_interval,
    thrust_space,
    weakest_direction,
    wrench_set_distance,
    zero_margin_angle,
)
from multilift.evaluation.wrench_report import (
    SEED_TABLE,
    format_seed_table,
    format_wrench_report,
    plot_wrench,
    seed_table,
    wrench_report,
)

pytestmark = pytest.mark.unit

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


# ------------------------------------------------------------------ zonotope margin
@pytest.mark.parametrize("d,m", [(3, 3), (3, 4), (3, 6), (6, 6), (6, 7)])
def test_capacity_margin_equals_convex_hull(d, m):
    rng = np.random.default_rng(10 * d + m)
    for _ in range(8):
        W, tmin, tmax, w = random_case(rng, d, m)
        assert capacity_margin(W, tmin, tmax, w) == pytest.approx(
            hull_margin(W, tmin, tmax, w), abs=1e-9
        )


@pytest.mark.parametrize("theta_deg", [10.0, 40.0, 71.5, 85.0])
def test_capacity_margin_symmetric_acts_equals_convex_hull(theta_deg):
    model = acts_model()
    u = symmetric_directions(np.radians(theta_deg), AZ)
    W, tmax, w = model.wrench_matrix(u), model.max_tensions(u), model.required_wrench()
    assert capacity_margin(W, 0.0, tmax, w) == pytest.approx(
        hull_margin(W, np.zeros(3), tmax, w), abs=1e-9
    )


def test_gamma_zero_on_facet_when_m_equals_d():
    rng = np.random.default_rng(1)
    for _ in range(10):
        W, tmin, tmax, _ = random_case(rng, 3, 3)
        t = tmin + rng.uniform(0.2, 0.8, 3) * (tmax - tmin)
        i = rng.integers(3)
        t[i] = tmax[i] if rng.random() < 0.5 else tmin[i]
        assert abs(capacity_margin(W, tmin, tmax, W @ t)) < 1e-12
        t_in = tmin + 0.5 * (tmax - tmin)
        assert capacity_margin(W, tmin, tmax, W @ t_in) > 0


def test_gamma_zero_at_zonotope_vertices_when_redundant():
    rng = np.random.default_rng(2)
    for _ in range(10):
        W, tmin, tmax, _ = random_case(rng, 3, 5)
        n = rng.normal(size=3)
        vertex = W @ np.where(n @ W > 0, tmax, tmin)  # support point: on the boundary
        assert abs(capacity_margin(W, tmin, tmax, vertex)) < 1e-12


def test_rank_deficient_W_gives_minus_distance():
    W = np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])  # rank 2, flat set
    tmin, tmax = np.zeros(3), np.ones(3)
    assert capacity_margin(W, tmin, tmax, np.array([1.0, 0.5, 0.0])) == 0.0
    w_out = np.array([3.0, 0.5, 0.2])
    ref = lsq_linear(W, w_out, bounds=(tmin, tmax))
    assert capacity_margin(W, tmin, tmax, w_out) == pytest.approx(
        -np.linalg.norm(W @ ref.x - w_out), abs=1e-9
    )
    # All cables vertical (theta = 0): only vertical force; the static load sits on the set.
    model = acts_model()
    u = symmetric_directions(0.0, AZ)
    assert capacity_margin(u.T, 0.0, model.max_tensions(u), model.required_wrench()) == 0.0


def test_parallel_columns_and_fixed_tensions_still_exact():
    rng = np.random.default_rng(3)
    W = rng.normal(size=(3, 4))
    W[:, 3] = 2.0 * W[:, 0]  # a degenerate column pair (skipped), W still full rank
    tmin, tmax = np.zeros(4), np.array([1.0, 2.0, 3.0, 1.5])
    for _ in range(5):
        w = W @ rng.uniform(-0.2, 1.2, 4)
        assert capacity_margin(W, tmin, tmax, w) == pytest.approx(
            hull_margin(W, tmin, tmax, w), abs=1e-9
        )
    point = np.full(3, 2.0)  # t_min = t_max: the set is one point, gamma = 0 on it
    W3 = rng.normal(size=(3, 3))
    assert capacity_margin(W3, point, point, W3 @ point) == pytest.approx(0.0, abs=1e-12)


def test_char_length_weights_moments():
    rng = np.random.default_rng(4)
    W, tmin, tmax, w = random_case(rng, 6, 7)
    scale = np.array([1, 1, 1, 1 / 0.4, 1 / 0.4, 1 / 0.4])
    assert capacity_margin(W, tmin, tmax, w, char_length=0.4) == pytest.approx(
        capacity_margin(W * scale[:, None], tmin, tmax, w * scale), abs=1e-12
    )
    with pytest.raises(ValueError, match="char_length"):
        capacity_margin(W[:3], tmin, tmax, w[:3], char_length=0.4)


def test_capacity_margin_rejects_bad_input():
    W = np.eye(3)
    with pytest.raises(ValueError, match="t_min <= t_max"):
        capacity_margin(W, 2.0, 1.0, np.zeros(3))
    with pytest.raises(ValueError, match="t_min <= t_max"):
        capacity_margin(W, 0.0, np.array([1.0, np.nan, 1.0]), np.zeros(3))
    with pytest.raises(ValueError, match="w_required"):
        capacity_margin(W, 0.0, 1.0, np.zeros(4))


# ------------------------------------------------------------------ properties
case_seeds = st.integers(0, 2**32 - 1)
sizes = st.sampled_from([(3, 3), (3, 4), (3, 5), (6, 6), (6, 8)])


@settings(max_examples=60, deadline=None)
@given(seed=case_seeds, size=sizes, step=st.floats(1e-6, 1.0))
def test_property_gamma_is_1_lipschitz(seed, size, step):
    rng = np.random.default_rng(seed)
    W, tmin, tmax, w = random_case(rng, *size)
    dw = rng.normal(size=size[0])
    dw *= step / np.linalg.norm(dw)
    change = capacity_margin(W, tmin, tmax, w + dw) - capacity_margin(W, tmin, tmax, w)
    assert abs(change) <= step * (1 + 1e-9) + 1e-12


@settings(max_examples=60, deadline=None)
@given(seed=case_seeds, size=sizes, s=st.floats(0.01, 100.0))
def test_property_gamma_scales_with_bounds_and_wrench(seed, size, s):
    rng = np.random.default_rng(seed)
    W, tmin, tmax, w = random_case(rng, *size)
    assert capacity_margin(W, s * tmin, s * tmax, s * w) == pytest.approx(
        s * capacity_margin(W, tmin, tmax, w), rel=1e-9, abs=1e-11 * s
    )


@settings(max_examples=60, deadline=None)
@given(seed=case_seeds, size=sizes)
def test_property_inside_iff_gamma_nonnegative(seed, size):
    rng = np.random.default_rng(seed)
    W, tmin, tmax, w = random_case(rng, *size)
    gamma = capacity_margin(W, tmin, tmax, w)
    assume(abs(gamma) > 1e-7)  # away from the boundary, where LP tolerances decide
    lp = linprog(np.zeros(size[1]), A_eq=W, b_eq=w, bounds=list(zip(tmin, tmax, strict=True)))
    assert (gamma >= 0) == (lp.status == 0)


# ------------------------------------------------------------------ tension spaces
def test_thrust_interval_matches_model_max_tensions_and_space():
    model = acts_model()
    u = symmetric_directions(np.radians(50.0), AZ)
    low, high = thrust_interval(u, np.tile(model.quad_mass[0] * model.g_vec, (3, 1)),
                                model.max_thrust)
    np.testing.assert_allclose(high, model.max_tensions(u), rtol=1e-14)
    assert np.all(low < 0)  # f_bar > m_i g: the lower thrust root never binds
    space = TensionSpace.from_model(model, u)
    np.testing.assert_allclose(space.box()[1], model.max_tensions(u), rtol=1e-14)
    np.testing.assert_allclose(space.thrusts(np.array(space.box()[1])), model.max_thrust)
    f_min, f_max = thrust_space(model)
    assert np.all(f_min == 0.0) and np.all(f_max == 18.0)


def test_coupled_space_is_the_seed_quadratic_constraint():
    model, quads, load = flycrane_like()
    u = model.cable_directions(quads, load)
    space = TensionSpace.from_model(model, u, t_min=0.1)
    assert space.coupled and len(space.pairs) == 3
    rng = np.random.default_rng(5)
    t = rng.uniform(-1.0, 25.0, size=(4000, 6))
    a = model.quad_mass[0] * model.g_vec
    seed_ok = np.ones(len(t), dtype=bool)
    for j, k in space.pairs:  # t_j^2 + t_k^2 + 2 t_j t_k u_j.u_k - 2 a.(t_j u_j + t_k u_k) + ...
        q = (t[:, j] ** 2 + t[:, k] ** 2 + 2 * t[:, j] * t[:, k] * (u[j] @ u[k])
             - 2 * (t[:, j] * (a @ u[j]) + t[:, k] * (a @ u[k])) + a @ a - 22.0**2)
        seed_ok &= q <= 0
    seed_ok &= np.all(t >= 0.1, axis=1)
    np.testing.assert_array_equal(space.contains(t, tol=0.0), seed_ok)
    assert 0 < seed_ok.sum() < len(t)
    static = model.static_tensions(u)
    assert space.contains(static)  # the hover tensions are feasible for this team


def test_coupled_support_function_matches_cvxpy():
    rng = np.random.default_rng(6)
    _, space = coupled_space_3d(rng)
    directions = rng.normal(size=(6, 3))
    h, t_star = space.support(directions)
    assert np.all(space.contains(t_star, tol=1e-7))
    for c, value in zip(directions, h, strict=True):
        t = cp.Variable(3)
        cons = [t >= space.t_min,
                cp.norm(t[0] * space.u[0] - space.apparent_weight[0]) <= 18.0,
                cp.norm(space.u[1:].T @ t[1:] - space.apparent_weight[1]) <= 18.0]
        assert value == pytest.approx(cp.Problem(cp.Maximize(c @ t), cons).solve(), abs=1e-6)


def test_empty_tension_space_gives_minus_inf():
    model = replace(acts_model(), max_thrust=np.full(3, 8.0))  # < m_i g: cannot hover
    u = symmetric_directions(np.radians(30.0), AZ)
    quads = np.array([0.0, 0.0, 1.0]) + u
    assert system_capacity_margin(model, quads, np.array([0.0, 0.0, 1.0])) == -np.inf
    fc, quads, load = flycrane_like()
    weak = replace(fc, max_thrust=np.full(3, 5.0))
    assert TensionSpace.from_model(weak, weak.cable_directions(quads, load)).is_empty()
    assert system_capacity_margin(weak, quads, load) == -np.inf


# ------------------------------------------------------------------ support-function method
def test_support_method_agrees_with_zonotope_on_uncoupled_systems():
    rng = np.random.default_rng(7)
    model = acts_model()
    for theta_deg in (20.0, 47.5, 65.0):
        u = symmetric_directions(np.radians(theta_deg), AZ) + 0.05 * rng.normal(size=(3, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        space = TensionSpace.from_model(model, u)
        W, (low, high) = model.wrench_matrix(u), space.box()
        for _ in range(3):
            w = W @ (low + rng.uniform(0.05, 0.95, 3) * (high - low))  # inside
            assert support_margin(W, space, w) == pytest.approx(
                capacity_margin(W, low, high, w), abs=1e-6
            )
        w_out = W @ (low + np.array([1.4, 0.5, -0.3]) * (high - low))
        outside, facet = support_margin(W, space, w_out), capacity_margin(W, low, high, w_out)
        ref = lsq_linear(W, w_out, bounds=(low, high), tol=1e-12)
        assert outside == pytest.approx(-np.linalg.norm(W @ ref.x - w_out), abs=1e-6)
        assert outside <= facet + 1e-9 < 0  # Euclidean distance >= largest facet violation


def test_coupled_margin_is_certified_in_3d_and_6d():
    rng = np.random.default_rng(8)
    W3, space3 = coupled_space_3d(rng)
    model, quads, load = flycrane_like()
    u = model.cable_directions(quads, load)
    cases = [
        (W3, space3, W3 @ np.array([3.0, 4.0, 5.0])),
        (model.wrench_matrix(u), TensionSpace.from_model(model, u), model.required_wrench()),
    ]
    for W, space, w in cases:
        gamma, normal = weakest_direction(W, space, w)
        assert gamma > 0.05
        # Upper bound: just beyond gamma along the weakest direction is outside A ...
        assert wrench_set_distance(W, space, w + 1.001 * gamma * normal) > 1e-6 * gamma
        # ... lower bound: the ball of radius 0.999 gamma lies in A ...
        for e in rng.normal(size=(8, len(w))):
            assert wrench_set_distance(W, space, w + 0.999 * gamma * e / np.linalg.norm(e)) < 1e-6
        # ... and no sampled direction beats it.
        sample = rng.normal(size=(20000, len(w)))
        sample /= np.linalg.norm(sample, axis=1, keepdims=True)
        assert support_gap(W, space, w, sample).min() >= gamma - 1e-9
    outside = cases[1][2] + np.array([0.0, 0.0, 80.0, 0.0, 0.0, 0.0])
    gamma_out = support_margin(cases[1][0], cases[1][1], outside)
    assert gamma_out == pytest.approx(-wrench_set_distance(cases[1][0], cases[1][1], outside))
    assert gamma_out < 0


def test_square_method_agrees_with_support_method():
    """Two independent exact methods for coupled sets with square W (m = d)."""
    rng = np.random.default_rng(9)
    model, quads, load = flycrane_like()
    signs = []
    for _ in range(12):
        u = model.cable_directions(quads + 0.1 * rng.normal(size=(3, 3)), load)
        space, W = TensionSpace.from_model(model, u), model.wrench_matrix(u)
        w = model.required_wrench(external_wrench=rng.normal(size=6) * [1, 1, 1, 0.05, 0.05, 0.05])
        gamma = square_margin(W, space, w)
        assert gamma == pytest.approx(support_margin(W, space, w), abs=1e-6)
        signs.append(gamma > 0)
    assert 4 <= sum(signs) <= 8  # both inside and outside cases were compared
    W3, space3 = coupled_space_3d(rng)
    w3 = W3 @ np.array([3.0, 4.0, 5.0])
    assert square_margin(W3, space3, w3) == pytest.approx(support_margin(W3, space3, w3), abs=1e-6)
    parallel = replace(space3, u=space3.u[[0, 1, 1]])  # the pair's cables parallel: a slab
    assert square_margin(W3, parallel, w3) == pytest.approx(
        support_margin(W3, parallel, w3), abs=1e-6
    )
    acts = acts_model()
    u = symmetric_directions(np.radians(40.0), AZ)
    box = TensionSpace.from_model(acts, u)
    assert square_margin(u.T, box, acts.required_wrench()) == pytest.approx(
        capacity_margin(u.T, *box.box(), acts.required_wrench()), abs=1e-12
    )
    with pytest.raises(ValueError, match="square"):
        square_margin(np.ones((3, 4)), box, np.zeros(3))


def test_system_margin_dispatches_and_weights_moments():
    model, quads, load = flycrane_like()
    gamma = system_capacity_margin(model, quads, load)
    u = model.cable_directions(quads, load)
    space, W = TensionSpace.from_model(model, u), model.wrench_matrix(u)
    assert gamma == pytest.approx(square_margin(W, space, model.required_wrench()), abs=1e-12)
    assert gamma == pytest.approx(support_margin(W, space, model.required_wrench()), abs=1e-6)
    assert gamma > 0
    assert system_capacity_margin(model, quads, load, char_length=0.3) > gamma
    heavy = system_capacity_margin(replace(model, load_mass=20.0), quads, load)
    assert heavy < 0


# ------------------------------------------------------------------ whole system, dynamics
def test_system_margin_matches_direct_computation_for_acts():
    model = acts_model()
    u = symmetric_directions(np.radians(40.0), AZ)
    load = np.array([0.3, -0.2, 1.0])
    quads = load + model.lengths[:, None] * u
    direct = capacity_margin(u.T, 0.0, model.max_tensions(u), model.required_wrench())
    assert system_capacity_margin(model, quads, load) == pytest.approx(direct, abs=1e-12)
    assert symmetric_margin(model, np.radians(40.0)) == pytest.approx(direct, abs=1e-12)


def test_effect_of_dynamics():
    model = acts_model(1.15)
    theta = np.radians(40.0)
    accs = np.array([[0, 0, 0], [0, 0, 1.5], [0, 0, 4.0], [1.5, 0, 0], [0, 0, -1.5]], float)
    gammas = margin_over_acceleration(model, accs, theta)
    assert gammas[0] == pytest.approx(symmetric_margin(model, theta))
    assert gammas[2] < gammas[1] < gammas[0] < gammas[4]  # climbing costs margin ...
    assert gammas[3] < gammas[0]
    # ... unless the load is light and the limit is a slack cable (the t_min facet).
    light = margin_over_acceleration(acts_model(0.65), accs[:2], theta)
    assert light[1] > light[0]
    # The accelerating quadrotors lose tension capacity too (seed: tension space moves).
    u = symmetric_directions(theta, AZ)
    up = TensionSpace.from_model(model, u, quad_acc=[0.0, 0.0, 1.5]).box()[1]
    assert np.all(up < model.max_tensions(u))
    quads = np.array([0.0, 0.0, 1.0]) + u
    still = system_capacity_margin(model, quads, np.array([0, 0, 1.0]), load_acc=[0, 0, 1.5],
                                   quad_acc=np.zeros(3))
    assert gammas[1] < still < gammas[0]


def test_maps_over_theta_and_mass():
    model = acts_model(1.15)
    thetas = np.radians([20.0, 47.5, 71.5])
    over_theta = margin_over_theta(model, thetas)
    assert over_theta[1] > over_theta[0] > 0 and abs(over_theta[2]) < 0.05
    over_mass = margin_over_mass(model, [1.15, 1.65, 2.15], np.radians(40.0))
    assert np.all(np.diff(over_mass) < 0)
    assert over_mass[0] == pytest.approx(symmetric_margin(model, np.radians(40.0)))
    theta_zero = zero_margin_angle(model)
    assert symmetric_margin(model, theta_zero) == pytest.approx(0.0, abs=1e-8)
    assert symmetric_theta_at_zero_margin(load_system_config("acts", load={"mass": 1.15})) == (
        pytest.approx(np.degrees(theta_zero))
    )
    with pytest.raises(ValueError, match="uncoupled"):
        symmetric_margin(flycrane_like()[0], 0.5)


def test_limit_load_is_where_the_best_margin_vanishes():
    model = acts_model()
    bounds = (np.radians(35.0), np.radians(89.5))
    limit = limit_load(model, bounds)
    assert limit == pytest.approx(2.146, abs=2e-3)  # the seed's "ACTS limit: 2.15 kg"
    assert best_configuration(replace(model, load_mass=limit), bounds)[1] == pytest.approx(
        0.0, abs=1e-5
    )
    assert best_configuration(replace(model, load_mass=limit - 0.01), bounds)[1] > 0
    # Without the collision bound, nearly vertical cables hold 3 t_bar(0) / g.
    vertical = 3 * (18.0 - 1.05 * 9.81) / 9.81
    assert limit_load(model) == pytest.approx(vertical, abs=0.01)


# ------------------------------------------------------------------ singularities
def test_singularity_concurrent_and_coplanar_rigid_load():
    anchors = np.array([[0.3, 0, 0], [-0.15, 0.26, 0], [-0.15, -0.26, 0],
                        [0.2, 0.2, 0.05], [-0.2, 0.1, -0.05], [0.0, -0.3, 0.02]])
    apex = np.array([0.1, 0.0, 1.5])  # every cable aims at one point
    concurrent = singularity(apex - anchors, anchors)
    assert concurrent.concurrent and concurrent.singular and concurrent.rank == 3
    assert not concurrent.coplanar
    flat = anchors * np.array([1, 1, 0])
    in_plane = np.roll(flat, 1, axis=0) - flat
    coplanar = singularity(in_plane, flat)
    assert coplanar.coplanar and coplanar.singular and coplanar.rank <= 3
    model, quads, load = flycrane_like()
    u = model.cable_directions(quads, load)
    regular = singularity(u, model.anchors)
    assert not (regular.singular or regular.concurrent or regular.coplanar or regular.parallel)
    assert np.isfinite(regular.condition_number) and regular.sigma_min > 0.1
    # The same analysis from the wrench matrix alone (Pluecker columns).
    from_W = singularity(np.vstack([(apex - anchors).T, np.cross(anchors, apex - anchors).T]))
    assert from_W.concurrent and from_W.rank == 3


def test_singularity_point_mass_and_rank_deficient_W():
    flat = singularity(symmetric_directions(np.pi / 2, AZ).T)  # horizontal cables
    assert flat.coplanar and flat.singular and flat.rank == 2 and flat.concurrent
    assert flat.condition_number == np.inf
    vertical = singularity(symmetric_directions(0.0, AZ).T)
    assert vertical.parallel and vertical.rank == 1
    ok = singularity(symmetric_directions(np.radians(40.0), AZ).T)
    assert not ok.singular and not ok.coplanar and ok.rank == 3
    assert singularity(np.array([[1.0, 2.0, 3.0], [0, 0, 0], [1.0, 2.0, 3.0]])).rank == 1


# ------------------------------------------------------------------ seed table and report
def test_seed_table_reproduced():
    """gamma_bar must round to the seed's printed value (1 decimal; 2 for 0.25 N).

    theta(gamma = 0) within 1.5 deg: the seed rounds to 1 deg, and near the heavy loads
    the root moves 60 deg/kg (2.05 kg), so 25 g of unmodelled load in the prototype
    (hook, cable mass, thrust calibration) is 1.5 deg.
    """
    rows = seed_table()
    assert [r["mass_kg"] for r in rows] == [row[0] for row in SEED_TABLE]
    for r in rows:
        digits = 2 if r["seed_gamma_max_n"] == 0.25 else 1
        assert round(r["gamma_max_n"], digits) == r["seed_gamma_max_n"], r
        assert abs(r["theta_at_gamma_zero_deg"] - r["seed_theta_at_gamma_zero_deg"]) <= 1.5, r
    assert "seed" in format_seed_table(rows)


def test_wrench_report_contents_and_plots(tmp_path):
    report = wrench_report("acts", mass=1.15, thetas_deg=np.arange(5.0, 90.0, 5.0))
    json.dumps(report)
    assert report["system"] == "acts" and report["mass_kg"] == 1.15
    assert {"theta_deg", "gamma"} <= set(report["sweep"][0])
    assert report["gamma_max"] == pytest.approx(3.68, abs=0.01)
    assert report["theta_at_gamma_max_deg"] == pytest.approx(47.5, abs=0.5)
    assert report["theta_at_gamma_zero_deg"] == pytest.approx(71.5, abs=0.1)
    assert report["gamma_max"] >= max(r["gamma"] for r in report["sweep"])
    assert report["seed"]["gamma_max_n"] == 3.7
    text = format_wrench_report(report)
    assert "theta(gamma = 0)" in text and "71.50" in text
    paths = plot_wrench(report, tmp_path)
    assert [p.name for p in paths] == ["wrench_spaces.png", "gamma_over_theta.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)
    with pytest.raises(ValueError, match="ACTS-type"):
        wrench_report("flycrane", mass=0.3)
