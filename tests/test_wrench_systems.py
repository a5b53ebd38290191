"""Wrench analysis: coupled margins, whole systems, maps, singularities, the report."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import lsq_linear
from wrench_cases import AZ, acts_model, coupled_space_3d, flycrane_like

from multilift.configs.schema import load_system_config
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
    weakest_direction,
    wrench_set_distance,
    zero_margin_angle,
)
from multilift.evaluation.paper_tables import ACTS_WRENCH_TABLE as PAPER_TABLE
from multilift.evaluation.plots.wrench import plot_wrench
from multilift.evaluation.text_reports import format_paper_table, format_wrench_report
from multilift.evaluation.wrench_report import paper_table, wrench_report

pytestmark = pytest.mark.unit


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
    # The accelerating quadrotors lose tension capacity too (paper: tension space moves).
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
    assert limit == pytest.approx(2.146, abs=2e-3)  # the paper's "ACTS limit: 2.15 kg"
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


# ------------------------------------------------------------------ paper table and report
def test_paper_table_reproduced():
    """gamma_bar must round to the paper's printed value (1 decimal; 2 for 0.25 N).

    theta(gamma = 0) within 1.5 deg: the paper rounds to 1 deg, and near the heavy loads
    the root moves 60 deg/kg (2.05 kg), so 25 g of unmodelled load in the prototype
    (hook, cable mass, thrust calibration) is 1.5 deg.
    """
    rows = paper_table()
    assert [r["mass_kg"] for r in rows] == [row[0] for row in PAPER_TABLE]
    for r in rows:
        digits = 2 if r["paper_gamma_max_n"] == 0.25 else 1
        assert round(r["gamma_max_n"], digits) == r["paper_gamma_max_n"], r
        assert abs(r["theta_at_gamma_zero_deg"] - r["paper_theta_at_gamma_zero_deg"]) <= 1.5, r
    assert "paper" in format_paper_table(rows)


def test_wrench_report_contents_and_plots(tmp_path):
    report = wrench_report("acts", mass=1.15, thetas_deg=np.arange(5.0, 90.0, 5.0))
    json.dumps(report)
    assert report["system"] == "acts" and report["mass_kg"] == 1.15
    assert {"theta_deg", "gamma"} <= set(report["sweep"][0])
    assert report["gamma_max"] == pytest.approx(3.68, abs=0.01)
    assert report["theta_at_gamma_max_deg"] == pytest.approx(47.5, abs=0.5)
    assert report["theta_at_gamma_zero_deg"] == pytest.approx(71.5, abs=0.1)
    assert report["gamma_max"] >= max(r["gamma"] for r in report["sweep"])
    assert report["paper"]["gamma_max_n"] == 3.7
    text = format_wrench_report(report)
    assert "theta(gamma = 0)" in text and "71.50" in text
    paths = plot_wrench(report, tmp_path)
    assert [p.name for p in paths] == ["wrench_spaces.png", "gamma_over_theta.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)
    with pytest.raises(ValueError, match="ACTS-type"):
        wrench_report("flycrane", mass=0.3)
