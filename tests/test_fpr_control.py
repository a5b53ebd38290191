"""FPR control: the wrench observer and impedance on the model, then in closed loop.

Unit (numpy, the nominal model): the coordinate conversion of the impedance law against
finite differences, the quaternion of a rotation, and the momentum observer (eqs. 10-12)
on the model's own dynamics: its estimate of a constant external wrench follows
1 - exp(-K_O t). Closed loop (MuJoCo): every FPR controller flies its scenarios and the
errors it reaches are asserted; the observer's steady state lies within 5 % of the
applied wrench, the apparent stiffness within 10 % of K^d, and the contact force tracks
the desired push.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from multilift.configs.fpr_schema import FprConfig
from multilift.controllers.fpr_impedance import FprImpedance, MomentumObserver
from multilift.envs.models.fpr import FprModel, reduced_state
from multilift.envs.models.rotations import quaternion_from_rotation, quats_to_rots
from multilift.evaluation.episodes import run_episode

MODEL = FprModel.from_config(FprConfig())
HOME = np.concatenate([[0.0, 0.0, 1.0], np.zeros(3), np.full(3, np.deg2rad(45.0))])


@pytest.mark.unit
@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(
    lambda v: np.linalg.norm(v) > 1e-3))
def test_quaternion_from_rotation_inverts_quats_to_rots(values: list[float]) -> None:
    quat = np.asarray(values) / np.linalg.norm(values)
    out = quaternion_from_rotation(quats_to_rots(quat))
    assert out[0] >= 0 and abs(np.linalg.norm(out) - 1.0) < 1e-12
    np.testing.assert_allclose(abs(out @ quat), 1.0, atol=1e-12)  # q and -q: one rotation


@pytest.mark.unit
def test_reduced_state_rates_match_finite_differences() -> None:
    rng = np.random.default_rng(0)
    x, xd, xdd = HOME + rng.uniform(-0.3, 0.3, 9), rng.uniform(-1, 1, 9), rng.uniform(-1, 1, 9)
    q, nu, nu_dot = reduced_state(x, xd, xdd)
    h = 1e-6
    qp, nup, _ = reduced_state(x + h * xd + 0.5 * h * h * xdd, xd + h * xdd)
    qm, num, _ = reduced_state(x - h * xd + 0.5 * h * h * xdd, xd - h * xdd)
    rot = quats_to_rots(q[3:7])
    omega_skew = rot.T @ (quats_to_rots(qp[3:7]) - quats_to_rots(qm[3:7])) / (2 * h)
    omega = np.array([omega_skew[2, 1], omega_skew[0, 2], omega_skew[1, 0]])
    np.testing.assert_allclose(nu[3:6], omega, atol=1e-6)  # R^T R_dot = [omega]x
    np.testing.assert_allclose(nu_dot, (nup - num) / (2 * h), atol=1e-6)


@pytest.mark.unit
@pytest.mark.parametrize("k_o", [20.0, 40.0])
def test_observer_follows_a_constant_wrench_on_the_model(k_o: float) -> None:
    """On eq. 9 itself the estimate of a constant tau_e is 1 - exp(-K_O t) (discrete)."""
    dt = 0.0005  # the simple integrator's O(dt) error stays below 1 % of tau_e
    tau_e = np.array([2.0, -1.0, 0.5, 0.05, -0.1, 0.2, 0.1, -0.1, 0.05])
    q, _, _ = reduced_state(HOME, np.zeros(9))
    nu = np.zeros(9)
    hold = MODEL.gravity_vector(q)  # the actuation of the hover; tau_e accelerates the robot
    observer = MomentumObserver(MODEL, np.full(9, k_o))
    times = np.arange(0.0, 5.0 / k_o, dt)
    estimates = []
    for t in times:
        estimates.append(observer.update(np.array([t]), q[None], nu[None], hold[None])[0])
        acc = MODEL.acceleration(q, nu, hold + tau_e)
        # Semi-implicit Euler on the tree: position (quaternion by the body rate) then rates.
        nu = nu + dt * acc
        q = q.copy()
        q[:3] += dt * nu[:3]
        w = nu[3:6]
        dq = np.concatenate([[1.0], 0.5 * dt * w])
        w0, v0 = q[3], q[4:7]
        q[3:7] = np.concatenate([[w0 * dq[0] - v0 @ dq[1:]],
                                 w0 * dq[1:] + dq[0] * v0 + np.cross(v0, dq[1:])])
        q[3:7] /= np.linalg.norm(q[3:7])
        q[7:] += dt * nu[6:]
    est = np.asarray(estimates)
    expected = 1.0 - (1.0 - k_o * dt) ** np.arange(times.size)  # the discrete first order
    for k in (times.size // 5, times.size // 2, times.size - 1):
        np.testing.assert_allclose(est[k], expected[k] * tau_e, atol=0.01 * np.abs(tau_e).max())
    assert np.all(np.abs(est[-1] - tau_e) <= 0.05 * np.abs(tau_e) + 1e-9)  # within 5 % at 5/K_O


@pytest.mark.unit
def test_impedance_gains_are_checked_by_name() -> None:
    with pytest.raises(ValueError, match="stiffness"):
        FprImpedance.from_config(MODEL, 18.0, {"stiffness": {"position": -1.0}})
    with pytest.raises(ValueError, match="stifness"):
        FprImpedance.from_config(MODEL, 18.0, {"stifness": 1.0})
    with pytest.raises(ValueError, match="block"):
        FprImpedance.from_config(MODEL, 18.0, {"damping": {"position": [1.0, 2.0]}})


# --- closed loop in MuJoCo ---------------------------------------------------------------

#: Errors each controller must stay under (measured at seed 0: the README's table).
LIMITS = {  # RMS position (m), attitude (deg), leg angles (deg)
    ("impedance", "fpr/hover"): (0.01, 1.0, 0.5),
    ("impedance", "fpr/track"): (0.01, 1.0, 0.5),
    ("impedance", "fpr/teleop"): (0.005, 0.6, 0.3),
    ("decentralized-c", "fpr/hover"): (0.015, 2.5, 1.5),
    ("decentralized-nc", "fpr/hover"): (0.015, 2.0, 2.5),
}


@pytest.mark.integration
@pytest.mark.parametrize(("controller", "scenario"), sorted(LIMITS))
def test_controllers_fly_their_scenarios(controller: str, scenario: str) -> None:
    short = {"base": scenario, "name": scenario + "-short", "task": {"duration_s": 6.0}}
    metrics = run_episode("fpr", controller, short if "hover" in scenario else scenario,
                          seed=0).metrics
    pos, att, legs = LIMITS[(controller, scenario)]
    assert not metrics["crashed"] and metrics["success"]
    assert metrics["rms_position_error_m"] < pos
    assert metrics["rms_attitude_error_deg"] < att
    assert metrics["rms_angle_error_deg"] < legs


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["decentralized-c", "decentralized-nc"])
def test_decentralized_controllers_track(controller: str) -> None:
    metrics = run_episode("fpr", controller, "fpr/track", seed=0).metrics
    assert not metrics["crashed"]
    assert metrics["rms_position_error_m"] < 0.015
    assert metrics["rms_angle_error_deg"] < 2.5


@pytest.mark.integration
@pytest.mark.parametrize("fidelity", ["ideal_thrust", "rigid_body"])
def test_observer_and_apparent_stiffness_under_an_external_wrench(fidelity: str) -> None:
    """fpr/external-wrench: the estimate within 5 %, displacement = (K^d)^-1 F within 10 %."""
    import gymnasium as gym

    from multilift.controllers.registry import get_controller_spec
    from multilift.evaluation.policies import ControllerPolicy

    env = gym.make("multilift/FPR-v1", scenario="fpr/external-wrench", fidelity=fidelity)
    u = env.unwrapped
    controller = get_controller_spec("impedance").build(u.nominal_config(), None)
    policy = ControllerPolicy(controller, env)
    policy.reset()
    obs, _ = env.reset(seed=0)
    start = u.physical_state()["load_pos"]
    times, estimates = [], []
    truncated = False
    while not truncated:
        action, _ = policy.predict(obs)
        times.append(float(u.measurement()["time"]))
        estimates.append(policy.diagnostics()["wrench_estimate"])
        obs, _, terminated, truncated, _ = env.step(action)
        assert not terminated
    wrench = u.external_wrench()
    np.testing.assert_allclose(wrench, [3.0, -2.0, 0.0, 0.0, 0.0, 0.3], atol=1e-12)
    late = np.asarray(estimates)[np.asarray(times) > 8.0].mean(axis=0)
    assert np.linalg.norm(late[:3] - wrench[:3]) < 0.05 * np.linalg.norm(wrench[:3])
    assert np.linalg.norm(late[3:] - wrench[3:]) < 0.05 * np.linalg.norm(wrench[3:])
    if fidelity == "ideal_thrust":  # the time constant is 1/K_O where thrust is exact
        est = np.asarray(estimates)
        after = np.asarray(times) >= 2.0 - 1e-9
        frac = est[after, :3] @ wrench[:3] / (wrench[:3] @ wrench[:3])
        t63 = np.asarray(times)[after][np.argmax(frac >= 1 - np.exp(-1))] - 2.0
        assert t63 == pytest.approx(1.0 / 10.0, abs=0.011)
    stiffness = wrench[:2] / (u.physical_state()["load_pos"][:2] - start[:2])
    np.testing.assert_allclose(stiffness, controller._kd[:2], rtol=0.10)


@pytest.mark.integration
def test_contact_force_tracks_the_desired_push() -> None:
    metrics = run_episode("fpr", "impedance", "fpr/contact", seed=0).metrics
    assert not metrics["crashed"]
    assert metrics["mean_contact_force_n"] == pytest.approx(5.0, abs=0.25)
    assert metrics["rms_contact_force_error_n"] < 0.5
    assert metrics["wrench_estimation_error"] < 1.0


@pytest.mark.unit
def test_impedance_needs_the_measurement_time() -> None:
    controller = FprImpedance.from_config(MODEL, 18.0)
    q, _, _ = reduced_state(HOME, np.zeros(9))
    quads = MODEL.quadrotor_positions(q)
    meas = {"quad_pos": quads, "quad_vel": np.zeros((3, 3)), "load_pos": q[:3],
            "load_vel": np.zeros(3), "load_quat": q[3:7], "load_omega": np.zeros(3)}
    from multilift.envs.models.reference import Reference

    ref = Reference(0.0, HOME, np.zeros(9), np.zeros(9))
    with pytest.raises(ValueError, match="time"):
        controller.compute(meas, ref)
    thrust = controller.compute({**meas, "time": np.array(0.0)}, ref)
    # At rest at the reference with no estimate yet: the static thrusts of eq. 9.
    np.testing.assert_allclose(thrust, MODEL.static_thrusts(q), atol=1e-9)


@pytest.mark.unit
def test_virtual_camera_noise_has_the_paper_statistics() -> None:
    """Each agent's view of the platform: Gaussian 2 cm per axis, 2 deg per rotation axis."""
    from multilift.controllers.decentralized import PAPER_CAMERA, DecentralizedController

    ctrl = DecentralizedController(FprImpedance.from_config(MODEL, 18.0), "fpr",
                                   camera=PAPER_CAMERA, seed=3)
    q, _, _ = reduced_state(HOME, np.zeros(9))
    num = 4000
    meas = {"load_pos": np.tile(q[:3], (num, 1)), "load_quat": np.tile(q[3:7], (num, 1))}
    views = ctrl._own_measurements(meas, 3)
    err = views["load_pos"] - q[:3]
    np.testing.assert_allclose(err.std(axis=(0, 1)), 0.02, rtol=0.05)
    rel = views["load_quat"]  # the true attitude is the identity: rel is the noise itself
    angle = 2.0 * np.arcsin(np.clip(np.linalg.norm(rel[..., 1:], axis=-1), 0.0, 1.0))
    axis_comp = angle[..., None] * rel[..., 1:] / np.maximum(
        np.linalg.norm(rel[..., 1:], axis=-1, keepdims=True), 1e-12)
    np.testing.assert_allclose(np.rad2deg(axis_comp.std(axis=(0, 1))), 2.0, rtol=0.05)
    assert not np.allclose(views["load_pos"][:, 0], views["load_pos"][:, 1])  # per agent
