"""Wrench analysis: the zonotope capacity margin, its properties, tension spaces."""

from __future__ import annotations

from dataclasses import replace

import cvxpy as cp
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog, lsq_linear
from wrench_cases import AZ, acts_model, coupled_space_3d, flycrane_like, hull_margin, random_case

from multilift.envs.models.wrench import (
    TensionSpace,
    capacity_margin,
    symmetric_directions,
    system_capacity_margin,
    thrust_interval,
    thrust_space,
)

pytestmark = pytest.mark.unit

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


def test_coupled_space_is_the_paper_quadratic_constraint():
    model, quads, load = flycrane_like()
    u = model.cable_directions(quads, load)
    space = TensionSpace.from_model(model, u, t_min=0.1)
    assert space.coupled and len(space.pairs) == 3
    rng = np.random.default_rng(5)
    t = rng.uniform(-1.0, 25.0, size=(4000, 6))
    a = model.quad_mass[0] * model.g_vec
    paper_ok = np.ones(len(t), dtype=bool)
    for j, k in space.pairs:  # t_j^2 + t_k^2 + 2 t_j t_k u_j.u_k - 2 a.(t_j u_j + t_k u_k) + ...
        q = (t[:, j] ** 2 + t[:, k] ** 2 + 2 * t[:, j] * t[:, k] * (u[j] @ u[k])
             - 2 * (t[:, j] * (a @ u[j]) + t[:, k] * (a @ u[k])) + a @ a - 22.0**2)
        paper_ok &= q <= 0
    paper_ok &= np.all(t >= 0.1, axis=1)
    np.testing.assert_array_equal(space.contains(t, tol=0.0), paper_ok)
    assert 0 < paper_ok.sum() < len(t)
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
