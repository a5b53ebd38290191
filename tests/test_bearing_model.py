"""Bearing-rigid formations: the rigidity model and the gradient controller, pure numpy."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from multilift.controllers.bearing_gradient import BearingGradientController
from multilift.envs.models import bearing as bm

pytestmark = pytest.mark.unit


def _state(n, seed):
    return bm.generic_formation(n, np.random.default_rng(seed))


@pytest.mark.parametrize(("n", "kind"), [(3, "complete"), (5, "complete"), (4, "previous_two"),
                                         (7, "previous_two")])
def test_rigidity_matrix_matches_finite_differences(n, kind):
    p, psi = _state(n, 10 + n)
    edges = bm.rigid_graph(n, kind)
    jac = bm.rigidity_matrix(p, psi, edges)
    assert jac.shape == (3 * len(edges), 4 * n)
    q = np.concatenate([p, psi[:, None]], axis=1).ravel()
    h = 1e-6
    fd = np.zeros_like(jac)
    for col in range(4 * n):
        up, dn = q.copy(), q.copy()
        up[col] += h
        dn[col] -= h
        bu = bm.bearings(up.reshape(n, 4)[:, :3], up.reshape(n, 4)[:, 3], edges)
        bd = bm.bearings(dn.reshape(n, 4)[:, :3], dn.reshape(n, 4)[:, 3], edges)
        fd[:, col] = (bu - bd).ravel() / (2 * h)
    np.testing.assert_allclose(jac, fd, atol=1e-7)


def test_bearings_are_unit_and_in_the_observer_frame():
    p = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 1.0]])
    psi = np.array([np.pi / 2, 0.0, 0.0])
    beta = bm.bearings(p, psi, [(0, 1), (1, 0), (0, 2)])
    # Agent 0 faces +y, so agent 1 (world +x) lies on its right: body -y.
    np.testing.assert_allclose(beta[0], [0.0, -1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(beta[1], [-1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(beta[2], np.array([2.0, 0.0, 1.0]) / np.sqrt(5), atol=1e-12)


@pytest.mark.parametrize("n", [3, 4, 6, 9])
def test_kernel_holds_translations_collective_yaw_and_scaling(n):
    p, psi = _state(n, n)
    jac = bm.rigidity_matrix(p, psi, bm.complete_graph(n))
    motions = bm.trivial_motions(p)
    assert np.linalg.matrix_rank(motions) == 5
    np.testing.assert_allclose(jac @ motions, 0.0, atol=1e-12)
    # The collective yaw moves positions: yawing alone (positions fixed) changes bearings.
    yaw_only = np.zeros(4 * n)
    yaw_only[3::4] = 1.0
    assert np.linalg.norm(jac @ yaw_only) > 1e-3
    # Rotation about any other point is still a pure translation away from the trivial one.
    about_origin = motions[:, 3].copy()
    about_origin.reshape(n, 4)[:, :3] = np.cross([0.0, 0.0, 1.0], p)
    np.testing.assert_allclose(jac @ about_origin, 0.0, atol=1e-12)


@pytest.mark.parametrize("n", range(3, 11))
@pytest.mark.parametrize("kind", ["complete", "previous_two"])
def test_generated_graphs_are_rigid_for_generic_formations(n, kind):
    edges = bm.rigid_graph(n, kind, seed=n)
    for seed in range(3):
        p, psi = _state(n, 100 + seed)
        assert bm.is_bearing_rigid(p, psi, edges)
        assert bm.kernel_dimension(p, psi, edges) == 5
        assert bm.non_rigidity_reason(p, psi, edges) is None


@pytest.mark.parametrize("n", [3, 5, 8])
def test_previous_two_graph_is_minimally_rigid(n):
    edges = bm.previous_two_graph(n)
    assert len(edges) == 2 * n - 2
    p, psi = _state(n, 7)
    for k in range(len(edges)):
        assert not bm.is_bearing_rigid(p, psi, np.delete(edges, k, axis=0)), k


def test_four_agent_complete_graph_is_rigid():
    p, psi = _state(4, 3)
    assert bm.is_bearing_rigid(p, psi, bm.complete_graph(4))
    bm.assert_bearing_rigid(p, psi, bm.complete_graph(4))


def test_path_graphs_are_not_rigid_and_the_reason_names_the_kernel():
    p, psi = _state(4, 3)
    directed = [(0, 1), (1, 2), (2, 3)]
    assert not bm.is_bearing_rigid(p, psi, directed)
    reason = bm.non_rigidity_reason(p, psi, directed)
    assert "kernel dimension 10 > 5" in reason and "rank B = 6 < 4n - 5 = 11" in reason
    assert "agent(s) [3] measure no bearing" in reason
    both_ways = directed + [(j, i) for i, j in directed]
    assert bm.kernel_dimension(p, psi, both_ways) == 7  # one stretch per extra link
    with pytest.raises(ValueError, match="kernel dimension 7 > 5"):
        bm.assert_bearing_rigid(p, psi, both_ways)


def test_degenerate_frameworks_are_not_rigid():
    # Collinear agents: the complete graph loses rigidity (stretches along the line).
    p = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.5], [2.0, 2.0, 1.0], [3.5, 3.5, 1.75]])
    assert not bm.is_bearing_rigid(p, np.zeros(4), bm.complete_graph(4))
    assert "kernel dimension" in bm.non_rigidity_reason(p, np.zeros(4), bm.complete_graph(4))


@pytest.mark.parametrize(("edges", "match"), [
    ([(0, 0)], "self-loop"), ([(0, 1), (0, 1)], "duplicate"), ([(0, 4)], r"\[0, 3\)"),
    ([(0.0, 1.0)], "integer pairs"),
])
def test_bad_edges_are_refused(edges, match):
    p, psi = _state(3, 0)
    with pytest.raises(ValueError, match=match):
        bm.rigidity_matrix(p, psi, edges)


def test_coincident_agents_are_refused():
    p = np.zeros((2, 3))
    with pytest.raises(ValueError, match="coincident"):
        bm.bearings(p, np.zeros(2), [(0, 1)])


# --- the gradient controller ---------------------------------------------------------------


def test_controller_with_distances_is_the_rigidity_gradient():
    n = 5
    edges = bm.complete_graph(n)
    p, psi = _state(n, 1)
    pd, psid = _state(n, 2)
    beta, beta_d = bm.bearings(p, psi, edges), bm.bearings(pd, psid, edges)
    u = BearingGradientController(n, edges).compute(beta, beta_d, psi,
                                                   bm.edge_distances(p, edges))
    grad = bm.rigidity_matrix(p, psi, edges).T @ (beta - beta_d).ravel()  # grad of J
    np.testing.assert_allclose(u.ravel(), -grad, atol=1e-12)


def test_controller_keeps_centroid_and_scale_and_vanishes_at_the_goal():
    n = 6
    edges = bm.previous_two_graph(n)
    p, psi = _state(n, 4)
    pd, psid = _state(n, 5)
    ctrl = BearingGradientController(n, edges, gain_velocity=2.0, gain_yaw=0.5)
    u = ctrl.compute(bm.bearings(p, psi, edges), bm.bearings(pd, psid, edges), psi)
    assert np.abs(u).max() > 1e-2
    np.testing.assert_allclose(u[:, :3].sum(axis=0), 0.0, atol=1e-12)
    assert abs(np.sum((p - p.mean(axis=0)) * u[:, :3])) < 1e-12
    at_goal = ctrl.compute(bm.bearings(pd, psid, edges), bm.bearings(pd, psid, edges), psid)
    np.testing.assert_allclose(at_goal, 0.0, atol=1e-12)


def test_controller_body_frame_limits_and_yaw_sign():
    edges = [(0, 1), (1, 0)]
    p = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    psi = np.array([0.3, -1.0])
    beta = bm.bearings(p, psi, edges)
    rot = np.array([[np.cos(0.2), -np.sin(0.2), 0], [np.sin(0.2), np.cos(0.2), 0], [0, 0, 1]])
    beta_d = beta @ rot.T  # desired bearings turned +0.2 rad about z in both frames
    world = BearingGradientController(2, edges).compute(beta, beta_d, psi)
    # Bearings must turn +0.2 rad in the body frame: both agents yaw negatively.
    assert np.all(world[:, 3] < 0)
    body = BearingGradientController(2, edges, frame="body").compute(beta, beta_d, psi)
    for i in range(2):
        c, s = np.cos(psi[i]), np.sin(psi[i])
        np.testing.assert_allclose(body[i, :3], np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])
                                   @ world[i, :3], atol=1e-12)
    lim = BearingGradientController(2, edges, gain_velocity=100.0, gain_yaw=100.0,
                                    max_speed=0.5, max_yaw_rate=0.1)
    u = lim.compute(beta, beta_d, psi)
    assert np.all(np.linalg.norm(u[:, :3], axis=1) <= 0.5 + 1e-12)
    assert np.all(np.abs(u[:, 3]) <= 0.1 + 1e-12)
    with pytest.raises(ValueError, match="measured and desired"):
        lim.compute(beta[:1], beta_d, psi)


DT_S = 0.01
TOL = 1e-3


def _fly(n, seed, use_distances, max_steps):
    """Single integrators p_dot = v, psi_dot = w under the controller (explicit Euler)."""
    rng = np.random.default_rng(seed)
    edges = bm.rigid_graph(n, "complete")
    pd, psid = bm.generic_formation(n, rng)
    beta_d = bm.bearings(pd, psid, edges)
    p, psi = bm.generic_formation(n, rng, scale_m=4.0)
    assert bm.bearing_error(bm.bearings(p, psi, edges), beta_d) > 0.5  # a real task
    ctrl = BearingGradientController(n, edges)
    for step in range(max_steps):
        beta = bm.bearings(p, psi, edges)
        err = bm.bearing_error(beta, beta_d)
        if err < TOL:
            return step, err
        u = ctrl.compute(beta, beta_d, psi, bm.edge_distances(p, edges) if use_distances
                         else None)
        p, psi = p + DT_S * u[:, :3], psi + DT_S * u[:, 3]
    return None, err


@pytest.mark.integration
@pytest.mark.parametrize("n", [4, 6, 8])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_closed_loop_converges_from_random_states(n, seed):
    steps, err = _fly(n, seed, use_distances=False, max_steps=4000)
    assert steps is not None, f"bearing error {err:.2e} after {4000 * DT_S} s"


@pytest.mark.integration
@pytest.mark.parametrize("n", [4, 8])
def test_closed_loop_converges_with_distance_weights(n):
    steps, err = _fly(n, 3, use_distances=True, max_steps=8000)
    assert steps is not None, f"bearing error {err:.2e} after {8000 * DT_S} s"


# --- formation helpers ----------------------------------------------------------------------

@settings(max_examples=40, deadline=None)
@given(n=st.integers(3, 10), seed=st.integers(0, 10_000),
       motion=st.lists(st.floats(-2, 2), min_size=5, max_size=5))
def test_manoeuvres_lie_in_the_kernel_of_the_bearing_kinematics(n, seed, motion):
    p, psi = _state(n, seed)
    center = p.mean(axis=0) + np.array(motion[:3]) * 0.1
    qdot = bm.kernel_velocities(p, center, motion[:3], motion[3], motion[4] * 0.1)
    np.testing.assert_allclose(bm.rigidity_matrix(p, psi, bm.complete_graph(n)) @ qdot.ravel(),
                               0.0, atol=1e-9)


@pytest.mark.parametrize("n", [4, 6, 9])
def test_cyclic_and_nearest_graphs(n):
    edges = bm.cyclic_graph(n, 3)
    assert len(edges) == 3 * n and np.all(np.bincount(edges[:, 0]) == 3)
    np.testing.assert_array_equal(bm.cyclic_graph(n, n - 1)[:, 1] % n,
                                  bm.cyclic_graph(n, n - 1)[:, 1])
    p, psi = _state(n, 11)
    assert bm.is_bearing_rigid(p, psi, edges)
    near = bm.nearest_graph(p, 2)
    dist = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(n) * 1e9
    for i in range(n):
        assert set(near[near[:, 0] == i, 1]) == set(np.argsort(dist[i])[:2])
    with pytest.raises(ValueError, match="neighbours"):
        bm.cyclic_graph(n, n)


def test_facing_yaws_centre_the_camera_and_the_cone_test():
    p = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, -1.0, 0.0]])
    edges = [(0, 1), (0, 2), (1, 0), (2, 0)]
    yaws = bm.facing_yaws(p, edges)
    assert yaws[0] == pytest.approx(0.0)
    beta = bm.bearings(p, yaws, edges)
    np.testing.assert_allclose(np.degrees(np.arccos(beta[:2, 0])), 45.0)
    assert bm.in_field_of_view(beta, np.radians(46)).all()
    assert not bm.in_field_of_view(beta[:2], np.radians(44)).any()
    assert bm.in_field_of_view(-beta, None).all()
