"""The bearing-formation baselines: units, and flown in the simulator."""

import numpy as np
import pytest

from multilift.controllers.bearing_gradient import BearingGradient
from multilift.controllers.bearing_mpc import BearingMPC
from multilift.controllers.registry import get_controller_spec
from multilift.envs.models import bearing as bm
from multilift.envs.models.formation import FormationReference
from multilift.envs.systems.formation import BearingFormationEnv
from multilift.evaluation.runner import run_episode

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
def test_mpc_gains_are_checked_by_name():
    env = BearingFormationEnv(scenario="formation/converge-n4")
    with pytest.raises(ValueError, match="horizon"):
        BearingMPC.from_config(env.config, {"horizon": 0})
    with pytest.raises(ValueError, match="q_beta"):
        BearingMPC.from_config(env.config, {"q_beta": 75})
    assert get_controller_spec("bearing-mpc").system == "formation"


def _fly(controller, scenario, seed, gains=None, config=None, stop_at_convergence=True):
    env = BearingFormationEnv(scenario=scenario, config=config)
    ctrl = get_controller_spec(controller).build(env.config, gains)
    env.reset(seed=seed)
    ctrl.reset()
    info = {"bearing_error": env.bearing_error(), "termination": None, "time": 0.0}
    while True:
        command = ctrl.compute(env.measurement(), env.reference())
        action = np.clip(env.action_map.to_normalized(command), -1, 1)
        _, _, terminated, truncated, info = env.step(action)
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
            "effort", "success"} <= set(m)
    assert m["success"] and m["convergence_time_s"] < 10.0 and m["final_bearing_error"] < 0.01
    assert m["fov_violations"] is None and m["min_distance_m"] > 0.6


@pytest.mark.slow
def test_the_mpc_avoids_the_pillar_the_gradient_flies_into():
    _, grad = _fly("bearing-gradient", "formation/obstacle", 0, stop_at_convergence=False)
    assert grad["termination"] == "crash:quad_obstacle"
    _, mpc = _fly("bearing-mpc", "formation/obstacle", 0, stop_at_convergence=False)
    assert mpc["termination"] == "time_limit" and mpc["bearing_error"] < THRESHOLD
