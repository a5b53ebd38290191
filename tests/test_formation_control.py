"""The bearing-formation baselines: units, and flown in the simulator."""

import numpy as np
import pytest

from multilift.controllers import bearing_fixed_qp as bfq
from multilift.controllers import bearing_sparse_qp as sqp
from multilift.controllers.bearing_gradient import BearingGradient
from multilift.controllers.bearing_mpc import BearingMPC
from multilift.controllers.registry import get_controller_spec
from multilift.envs.models import bearing as bm
from multilift.envs.models.formation import FormationReference
from multilift.envs.systems.formation import BearingFormationEnv
from multilift.evaluation.episodes import run_episode

#: The convergence threshold the tests assert: RMS bearing error per edge (about rad).
THRESHOLD = 0.05


def _reference(model, center=(0.0, 0.0, 0.0), velocity=(0.0, 0.0, 0.0), yaw_rate=0.0,
               scale=0.0):
    return FormationReference(0.0, model.desired_bearings, np.asarray(velocity, float),
                              yaw_rate, scale, np.asarray(center, float))


def _measure(env):
    env.reset(seed=0)
    return env.measurement()


@pytest.mark.unit
def test_gradient_is_minus_the_rigidity_gradient_and_drops_unseen_edges():
    env = BearingFormationEnv(scenario="formation/converge-n6", config={
        "sensing": {"bearing_noise_deg": 0.0, "range_noise_m": 0.0}})
    meas = _measure(env)
    ctrl = BearingGradient.from_config(env.config, {"gain_velocity": 1e-3, "gain_yaw": 1e-3})
    model = env.formation
    u = ctrl.compute(meas, _reference(model, meas["quad_pos"].mean(axis=0)))
    st = env.physical_state()
    grad = bm.rigidity_matrix(st["quad_pos"], st["yaw"], model.edges).T @ (
        st["bearings"] - model.desired_bearings).ravel()
    np.testing.assert_allclose(u.ravel(), -1e-3 * grad, atol=1e-12)
    hidden = dict(meas, visible=np.zeros(model.m, bool), bearings=0 * meas["bearings"],
                  ranges=0 * meas["ranges"])
    np.testing.assert_array_equal(ctrl.compute(hidden, _reference(model)), 0.0)


@pytest.mark.unit
def test_manoeuvre_is_added_along_the_kernel():
    env = BearingFormationEnv(scenario="formation/converge-n4")
    meas = _measure(env)
    ctrl = BearingGradient.from_config(env.config)
    center = meas["quad_pos"].mean(axis=0)
    still = ctrl.compute(meas, _reference(env.formation, center))
    ref = _reference(env.formation, center, [0.1, 0.0, 0.0], 0.05, 0.01)
    moved = BearingGradient.from_config(env.config, {"gain_velocity": 1e-9,
                                                     "gain_yaw": 1e-9}).compute(meas, ref)
    kernel = bm.trivial_motions(meas["quad_pos"])
    coef, *_ = np.linalg.lstsq(kernel, moved.ravel(), rcond=None)
    np.testing.assert_allclose(kernel @ coef, moved.ravel(), atol=1e-6)  # in the kernel
    np.testing.assert_allclose(moved[:, 3], 0.05, atol=1e-6)
    assert np.linalg.norm(still) > 0.0


@pytest.mark.unit
def test_mpc_respects_input_bounds_and_lowers_the_predicted_error():
    env = BearingFormationEnv(scenario="formation/converge-n4")
    meas = _measure(env)
    model = env.formation
    for centralized in (False, True):
        ctrl = BearingMPC.from_config(env.config, {"centralized": centralized})
        u = ctrl.compute(meas, _reference(model, meas["quad_pos"].mean(axis=0)))
        assert np.all(np.abs(u[:, :3]) <= model.max_speed + 1e-9)
        assert np.all(np.abs(u[:, 3]) <= model.max_yaw_rate + 1e-9)
        jac = bm.rigidity_matrix(meas["quad_pos"], meas["yaw"], model.edges)
        err = meas["bearings"] - model.desired_bearings
        after = err.ravel() + model.dt * jac @ u.ravel()
        assert np.linalg.norm(after) < np.linalg.norm(err) - 1e-3
        assert ctrl.failures == 0 and len(ctrl.solve_times) == (1 if centralized else 4)


@pytest.mark.unit
@pytest.mark.parametrize("scenario", ["formation/fov-turn", "formation/obstacle"])
def test_sparse_and_condensed_centralized_qps_agree(scenario):
    """The same problem in two forms (cone, collision and obstacle rows included)."""
    env = BearingFormationEnv(scenario=scenario)
    forms = [BearingMPC.from_config(env.config, {"centralized": True, "qp_form": form})
             for form in ("sparse", "condensed")]
    env.reset(seed=0)
    for _ in range(5):
        meas, ref = env.measurement(), env.reference()
        sparse, condensed = (ctrl.compute(meas, ref) for ctrl in forms)
        np.testing.assert_allclose(sparse, condensed, atol=5e-3)
        env.step(np.clip(env.action_map.to_normalized(sparse), -1, 1))
    assert max(np.abs(sparse).max(), np.abs(condensed).max()) > 0.05
    assert forms[0].failures == forms[1].failures == 0


@pytest.mark.unit
@pytest.mark.parametrize("scenario", ["formation/fov-turn", "formation/obstacle"])
@pytest.mark.parametrize("centralized", [False, True])
def test_fixed_and_dynamic_patterns_solve_the_same_qps(scenario, centralized, monkeypatch):
    """On recorded states, each agent's QP (or the centralized sparse one) with every row
    kept (OSQP set up once, updated) and with the active rows only (set up anew): the same
    plans."""
    env = BearingFormationEnv(scenario=scenario)
    env.reset(seed=0)
    states = []
    flown = BearingMPC.from_config(env.config, {"qp_pattern": "dynamic",
                                                "centralized": centralized})
    for _ in range(8):
        states.append((env.measurement(), env.reference(), flown._plans.copy(),
                       flown._last.copy()))
        env.step(np.clip(env.action_map.to_normalized(flown.compute(*states[-1][:2])), -1, 1))

    def first_inputs(pattern):
        ctrl = BearingMPC.from_config(env.config, {"qp_pattern": pattern,
                                                   "centralized": centralized})
        out = []
        for meas, ref, plans, last in states:
            ctrl._plans, ctrl._last = plans.copy(), last.copy()
            out.append(ctrl.compute(meas, ref))
        assert ctrl.failures == 0
        return np.array(out), ctrl

    shipped, fixed = first_inputs("fixed")
    # One OSQP instance per agent (or one centralized), kept.
    assert len(fixed._qps) == (0 if centralized else env.formation.n)
    assert (fixed._sparse_qp is not None) == centralized
    monkeypatch.setitem(bfq.SETTINGS, "eps_abs", 1e-8)
    monkeypatch.setitem(bfq.SETTINGS, "eps_rel", 1e-8)
    monkeypatch.setitem(bfq.SETTINGS, "max_iter", 100000)
    exact = {pattern: first_inputs(pattern)[0] for pattern in ("fixed", "dynamic")}
    np.testing.assert_allclose(exact["fixed"], exact["dynamic"], atol=1e-5)
    # At the shipped tolerance (1e-4 on the residuals) the warm plans are that close.
    np.testing.assert_allclose(shipped, exact["dynamic"], atol=2e-2)
    assert np.abs(shipped).max() > 0.05


@pytest.mark.unit
def test_fixed_pattern_keeps_every_possible_row():
    env = BearingFormationEnv(scenario="formation/obstacle")
    ctrl = BearingMPC.from_config(env.config)
    model, n_p = env.formation, ctrl.gains.horizon
    slots = ctrl._slots(np.array([0]))
    cone = model.fov_half_angle is not None
    edges = [e for e in range(model.m) if 0 in model.edges[e]]
    assert list(slots.edges) == edges
    assert slots.count == len(edges) * cone + (model.n - 1) + 1 + len(model.obstacle_radii)
    mask = slots.mask(np.array([0]), n_p)
    assert mask.shape == (n_p * slots.count, 4 * n_p)
    np.testing.assert_array_equal(mask[:n_p, 0::4], np.eye(n_p) > 0)  # row k: X(k)


@pytest.mark.unit
@pytest.mark.parametrize("scenario", ["formation/fov-turn", "formation/obstacle"])
@pytest.mark.parametrize("centralized", [False, True])
def test_the_qps_over_displacements_stay_inside_their_fixed_pattern(scenario, centralized,
                                                                    monkeypatch):
    """Each condensed QP's Hessian and soft rows over X are nonzero only where the fixed
    pattern stores entries (OSQP would drop any other), and X = C U, U = D X invert."""
    env = BearingFormationEnv(scenario=scenario)
    ctrl = BearingMPC.from_config(env.config, {"centralized": centralized,
                                               "qp_form": "condensed"})
    n_p, solve, checked = ctrl.gains.horizon, ctrl._osqp, []

    def check(agents, slots, p_mat, q_vec, soft, lows, guess):
        assert not np.any(p_mat[~bfq.hessian_mask(agents.size, n_p)])
        assert not np.any(soft[~slots.mask(agents, n_p)])
        checked.append(np.count_nonzero(np.isfinite(lows)))
        return solve(agents, slots, p_mat, q_vec, soft, lows, guess)

    monkeypatch.setattr(ctrl, "_osqp", check)
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.clip(env.action_map.to_normalized(
            ctrl.compute(env.measurement(), env.reference())), -1, 1))
    assert min(checked) > 0 and ctrl.failures == 0  # soft rows were active
    rng = np.random.default_rng(0)
    u, mat = rng.normal(size=8 * n_p), rng.normal(size=(3, 8 * n_p))
    np.testing.assert_allclose(bfq.differences(bfq.cumulative(u, n_p), n_p), u, atol=1e-12)
    np.testing.assert_allclose(bfq.times_c(bfq.times_d(mat, n_p), n_p), mat, atol=1e-12)
    x = bfq.cumulative(u, n_p)
    np.testing.assert_allclose(bfq.times_d(mat, n_p) @ x, mat @ u, atol=1e-12)  # S D X = S U
    assert bfq.times_c(np.zeros((0, 8 * n_p)), n_p).shape == (0, 8 * n_p)  # no row active


@pytest.mark.unit
def test_triplet_pattern_keeps_zeros_sums_duplicates_and_refuses_other_positions():
    rows, cols = np.array([0, 2, 0, 1]), np.array([0, 0, 0, 2])
    pattern = sqp.TripletPattern(rows, cols, (3, 3))
    data = pattern.data(rows, cols, np.array([1.0, 0.0, 2.0, 5.0]))
    mat = pattern.matrix(data)
    assert mat.nnz == 3  # the zero at (2, 0) stays stored
    np.testing.assert_array_equal(mat.toarray(), [[3, 0, 0], [0, 0, 5], [0, 0, 0]])
    with pytest.raises(ValueError, match="fixed pattern"):
        pattern.data(rows[:3], cols[:3], np.ones(3))


@pytest.mark.unit
def test_sparse_layout_dynamics_and_warm_start():
    layout = sqp.SparseLayout(n=3, horizon=4)
    plans = np.random.default_rng(0).normal(size=(3, 4, 4))
    z = sqp.warm_start(layout, plans, dt=0.05)
    np.testing.assert_allclose(sqp.dynamics(layout, 0.05) @ z, 0.0, atol=1e-12)
    np.testing.assert_array_equal(sqp.inputs(layout, z), plans)
    assert sorted(np.concatenate([layout.u(k, a, c).ravel() for k in range(4) for a in
                                  range(3) for c in range(4)] + [layout.x(k, a, c).ravel()
                                  for k in range(4) for a in range(3) for c in range(4)])
                  ) == list(range(layout.size))


@pytest.mark.unit
def test_mpc_gains_are_checked_by_name():
    env = BearingFormationEnv(scenario="formation/converge-n4")
    with pytest.raises(ValueError, match="horizon"):
        BearingMPC.from_config(env.config, {"horizon": 0})
    with pytest.raises(ValueError, match="qp_form"):
        BearingMPC.from_config(env.config, {"qp_form": "dense"})
    with pytest.raises(ValueError, match="q_beta"):
        BearingMPC.from_config(env.config, {"q_beta": 75})
    assert get_controller_spec("bearing-mpc").system == "formation"


def _fly(controller, scenario, seed, gains=None, config=None, stop_at_convergence=True,
         out_of_view=None):
    """Fly to convergence or the episode's end; ``out_of_view`` collects each period's count."""
    env = BearingFormationEnv(scenario=scenario, config=config)
    ctrl = get_controller_spec(controller).build(env.config, gains)
    env.reset(seed=seed)
    ctrl.reset()
    info = {"bearing_error": env.bearing_error(), "termination": None, "time": 0.0}
    while True:
        command = ctrl.compute(env.measurement(), env.reference())
        action = np.clip(env.action_map.to_normalized(command), -1, 1)
        _, _, terminated, truncated, info = env.step(action)
        if out_of_view is not None:
            out_of_view.append(info["out_of_view"])
        if (stop_at_convergence and info["bearing_error"] < THRESHOLD) or terminated \
                or truncated:
            return env, info


@pytest.mark.integration
@pytest.mark.parametrize("scenario", ["formation/converge-n4", "formation/converge-n6",
                                      "formation/converge-n8"])
@pytest.mark.parametrize("controller", ["bearing-gradient", "bearing-mpc"])
def test_both_controllers_converge_from_random_starts(controller, scenario):
    env, info = _fly(controller, scenario, seed=1)
    assert info["termination"] is None, info["termination"]
    assert info["bearing_error"] < THRESHOLD
    assert info["time"] < 20.0


@pytest.mark.integration
def test_centralized_mpc_converges():
    _, info = _fly("bearing-mpc", "formation/converge-n4", seed=2, gains={"centralized": True})
    assert info["bearing_error"] < THRESHOLD and info["termination"] is None


@pytest.mark.integration
def test_bench_rows_of_a_formation_run():
    res = run_episode("formation", "bearing-gradient", "formation/converge-n4", 0)
    m = res.metrics
    assert {"convergence_time_s", "final_bearing_error", "fov_violations", "min_distance_m",
            "effort", "min_rigidity_singular_value", "success"} <= set(m)
    assert m["success"] and m["convergence_time_s"] < 10.0 and m["final_bearing_error"] < 0.01
    assert m["min_rigidity_singular_value"] > 0.0
    assert m["fov_violations"] is None and m["min_distance_m"] > 0.6


@pytest.mark.slow
def test_the_mpc_avoids_the_pillar_the_gradient_flies_into():
    _, grad = _fly("bearing-gradient", "formation/obstacle", 0, stop_at_convergence=False)
    assert grad["termination"] == "crash:quad_obstacle"
    _, mpc = _fly("bearing-mpc", "formation/obstacle", 0, stop_at_convergence=False)
    assert mpc["termination"] == "time_limit" and mpc["bearing_error"] < THRESHOLD


@pytest.mark.slow
def test_with_fixed_places_in_fov_turn_the_gradient_loses_bearings_the_mpc_keeps_them():
    grad = run_episode("formation", "bearing-gradient", "formation/fov-turn-fixed", 0).metrics
    assert grad["fov_violations"] > 10
    mpc = run_episode("formation", "bearing-mpc", "formation/fov-turn-fixed", 0).metrics
    assert mpc["fov_violations"] == 0 and not mpc["crashed"]


@pytest.mark.integration
@pytest.mark.parametrize("seed", [0, 1])
def test_with_places_assigned_from_the_start_the_mpc_converges_in_fov_turn_keeping_the_view(
        seed):
    """Seed 0 starts in the ring's mirrored cyclic order, where the MPC with fixed places
    stalls (README, bearing formations); seed 1 gets a relabelling that is no turn of the
    ring. With the places assigned at reset, it converges with every bearing in its cone."""
    seen = []
    env, info = _fly("bearing-mpc", "formation/fov-turn", seed, out_of_view=seen)
    assert info["bearing_error"] < THRESHOLD and info["termination"] is None
    assert env.formation is not env.labelled_formation and max(seen) == 0


@pytest.mark.integration
@pytest.mark.parametrize("controller", ["bearing-gradient", "bearing-mpc"])
def test_the_rows_say_how_near_the_singularity_each_controller_passed(controller):
    """The desired shape passes through a singular one at 13 s: the run's smallest
    non-trivial singular value of B falls far below the start's, and the team still
    reaches the end shape (the episode is cut at 19 s, 1 s after the morph ends)."""
    res = run_episode("formation", controller, {"base": "formation/singularity",
                                                "task": {"duration_s": 19.0}}, 0)
    m = res.metrics
    assert m["min_rigidity_singular_value"] < 0.005 and m["success"]
