"""Fly-Crane kinematics (eqs. (1)-(3)) and the robust kinematic controller (eq. (5))."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from multilift.configs.schema import load_system_config
from multilift.controllers.flycrane_robust import (
    FlyCraneRobustController,
    configuration_error,
)
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.flycrane import (
    FlyCraneModel,
    euler_from_rotation,
    rotation_from_euler,
)
from multilift.envs.models.reference import Reference
from multilift.envs.models.rotations import rotation_from_quaternion

pytestmark = pytest.mark.unit

CFG = load_system_config("flycrane")
MODEL = FlyCraneModel.from_config(CFG)
HOME = MODEL.q_home


def random_configurations(n: int, seed: int = 0) -> np.ndarray:
    """Configurations near home: +-0.5 m, +-0.4 rad on every angle."""
    rng = np.random.default_rng(seed)
    spread = np.r_[np.full(3, 0.5), np.full(6, 0.4)]
    return HOME + spread * rng.uniform(-1, 1, (n, 9))


def numeric_jacobian(model: FlyCraneModel, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    cols = [
        (model.forward_kinematics(q + h * e) - model.forward_kinematics(q - h * e)).ravel()
        / (2 * h)
        for e in np.eye(9)
    ]
    return np.stack(cols, axis=1)


def measurement_of(model: FlyCraneModel, q: np.ndarray) -> dict[str, np.ndarray]:
    rot = rotation_from_euler(q[3:6])
    return {
        "quad_pos": model.forward_kinematics(q),
        "quad_vel": np.zeros((3, 3)),
        "load_pos": q[:3].copy(),
        "load_quat": Rotation.from_matrix(rot).as_quat(scalar_first=True),
        "load_vel": np.zeros(3),
        "load_omega": np.zeros(3),
    }


# ------------------------------------------------------------------ config and home


def test_config_is_a_taut_far_from_singular_flycrane() -> None:
    assert CFG.name == "flycrane" and CFG.load.type == "rigid_body"
    assert [c.quadrotor for c in CFG.cables] == [0, 0, 1, 1, 2, 2]
    np.testing.assert_allclose(HOME[6:], np.deg2rad(60.0))
    cables = CableSystemModel.from_config(CFG)
    rot = rotation_from_euler(HOME[3:6])
    u = MODEL.cable_directions(HOME)
    tensions = cables.static_tensions(u, rot)
    assert np.all(tensions > 0.5)  # all six cables taut, about 0.67 N
    thrust = np.linalg.norm(cables.thrust_vectors(tensions, u), axis=1)
    assert np.all(thrust < 0.6 * CFG.quadrotor.max_thrust)
    quads = MODEL.forward_kinematics(HOME)
    gaps = [np.linalg.norm(quads[i] - quads[j]) for i, j in ((0, 1), (1, 2), (0, 2))]
    assert min(gaps) > 4 * CFG.quadrotor.radius
    sing = MODEL.singularity_measure(HOME)
    assert not sing.singular and sing.sigma_min > 0.5


def test_cable_lengths_and_directions_match_cable_system_model() -> None:
    cables = CableSystemModel.from_config(CFG)
    for q in random_configurations(20):
        quads = MODEL.forward_kinematics(q)
        rot = rotation_from_euler(q[3:6])
        vec = cables.cable_vectors(quads, q[:3], rot)
        np.testing.assert_allclose(np.linalg.norm(vec, axis=1), MODEL.lengths, atol=1e-12)
        np.testing.assert_allclose(
            MODEL.cable_directions(q), cables.cable_directions(quads, q[:3], rot), atol=1e-12
        )


def test_alpha_is_the_dihedral_angle_from_the_outside() -> None:
    q = HOME.copy()
    q[6:] = np.pi / 2  # cable planes vertical: quadrotors straight above their sides
    quads = MODEL.forward_kinematics(q)
    side_mid = 0.5 * (MODEL.anchors[0::2] + MODEL.anchors[1::2])
    np.testing.assert_allclose(quads[:, :2], side_mid[:, :2] + q[:2], atol=1e-12)
    q[6:] = np.deg2rad(30.0)  # below 90 deg they lean outwards
    radial = np.linalg.norm(MODEL.forward_kinematics(q)[:, :2], axis=1)
    assert np.all(radial > np.linalg.norm(side_mid[:, :2], axis=1))


# ------------------------------------------------------------------- derivatives


def test_jacobian_matches_finite_differences() -> None:
    for q in random_configurations(10, seed=1):
        np.testing.assert_allclose(MODEL.jacobian(q), numeric_jacobian(MODEL, q), atol=1e-8)


def test_jacobian_dot_matches_finite_differences() -> None:
    rng = np.random.default_rng(2)
    h = 1e-6
    for q in random_configurations(10, seed=2):
        q_dot = rng.normal(0, 1, 9)
        numeric = (MODEL.jacobian(q + h * q_dot) - MODEL.jacobian(q - h * q_dot)) / (2 * h)
        np.testing.assert_allclose(MODEL.jacobian_dot(q, q_dot), numeric, atol=1e-8)


# --------------------------------------------------------------------- inverse map


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.floats(-2, 2), min_size=3, max_size=3),
    st.floats(-1.2, 1.2),
    st.floats(-1.2, 1.2),
    st.floats(-3.0, 3.0),
    st.lists(st.floats(0.1, 3.0), min_size=3, max_size=3),
)
def test_inverse_map_inverts_forward_kinematics(
    pos: list[float], phi: float, theta: float, psi: float, alpha: list[float]
) -> None:
    q = np.r_[pos, phi, theta, psi, alpha]
    quads = MODEL.forward_kinematics(q)
    q_back = MODEL.configuration_from_poses(quads, q[:3], rotation_from_euler(q[3:6]))
    np.testing.assert_allclose(q_back, q, atol=1e-9)


def test_euler_and_quaternion_helpers_round_trip() -> None:
    for q in random_configurations(10, seed=3):
        rot = rotation_from_euler(q[3:6])
        np.testing.assert_allclose(euler_from_rotation(rot), q[3:6], atol=1e-12)
        expected = Rotation.from_euler("ZYX", q[[5, 4, 3]]).as_matrix()
        np.testing.assert_allclose(rot, expected, atol=1e-12)
        quat = Rotation.from_matrix(rot).as_quat(scalar_first=True)
        np.testing.assert_allclose(rotation_from_quaternion(2.0 * quat), rot, atol=1e-12)


def test_inverse_map_tolerates_a_different_true_system() -> None:
    true = MODEL.with_cable_length_scale(1.1)
    q = random_configurations(1, seed=4)[0]
    back = MODEL.configuration_from_poses(
        true.forward_kinematics(q), q[:3], rotation_from_euler(q[3:6])
    )
    np.testing.assert_allclose(back, q, atol=1e-12)  # alpha is a plane angle, not a length


# ------------------------------------------------------------------ singularities


def test_singular_configurations_are_detected() -> None:
    flat = HOME.copy()
    flat[6:] = 0.0  # all six cables in the load plane
    sing = MODEL.singularity_measure(flat)
    assert sing.singular and sing.sigma_min < 1e-9
    gimbal = HOME.copy()
    gimbal[4] = np.pi / 2  # ZYX Euler singularity
    assert MODEL.singularity_measure(gimbal).singular


# ---------------------------------------------------------------------- errors


def test_infeasible_inputs_raise_value_errors() -> None:
    with pytest.raises(ValueError, match="triangle"):
        MODEL.with_cable_length_scale(0.2)
    anchors = MODEL.anchors.copy()
    anchors[0, 2] = 0.05
    with pytest.raises(ValueError, match="load plane"):
        MODEL.with_parameters(anchors=anchors)
    with pytest.raises(ValueError, match="q must be 9"):
        MODEL.forward_kinematics(np.zeros(8))
    quads = MODEL.forward_kinematics(HOME)
    rot = np.eye(3)
    with pytest.raises(ValueError, match="rotation"):
        MODEL.configuration_from_poses(quads, HOME[:3], 2.0 * rot)
    on_line = quads.copy()
    on_line[1] = HOME[:3] + MODEL.anchors[2] + 0.3 * (MODEL.anchors[3] - MODEL.anchors[2])
    with pytest.raises(ValueError, match="quadrotor 1 lies on the line"):
        MODEL.configuration_from_poses(on_line, HOME[:3], rot)
    with pytest.raises(ValueError, match="Euler singularity"):
        euler_from_rotation(rotation_from_euler([0.0, np.pi / 2, 0.0]))
    with pytest.raises(ValueError, match="Fly-Crane"):
        FlyCraneModel.from_config(load_system_config("acts"))


def test_perturbed_model_keeps_the_home_and_scales_the_cables() -> None:
    longer = MODEL.with_cable_length_scale(1.1)
    np.testing.assert_allclose(longer.lengths, 1.1 * MODEL.lengths)
    np.testing.assert_array_equal(longer.q_home, MODEL.q_home)
    assert not np.allclose(longer.jacobian(HOME), MODEL.jacobian(HOME))


# ---------------------------------------------------------------------- controller


def test_controller_gains_come_from_the_yaml_and_are_validated() -> None:
    ctrl = FlyCraneRobustController.from_config(MODEL)
    assert ctrl.action_level == "velocity" and ctrl.gains.k_q == pytest.approx(0.38)
    assert FlyCraneRobustController.from_config(MODEL, {"k_q": 0.5}).gains.k_q == 0.5
    with pytest.raises(ValueError, match="k_gain"):
        FlyCraneRobustController.from_config(MODEL, {"k_gain": 1.0})
    with pytest.raises(ValueError, match="k_q"):
        FlyCraneRobustController.from_config(MODEL, {"k_q": -1.0})


def test_controller_feeds_forward_at_zero_error() -> None:
    ctrl = FlyCraneRobustController.from_config(MODEL)
    q_d = random_configurations(1, seed=5)[0]
    q_dot_d = np.random.default_rng(5).normal(0, 0.1, 9)
    v = ctrl.compute(measurement_of(MODEL, q_d), Reference(0.0, q_d, q_dot_d, np.zeros(9)))
    assert v.shape == (3, 3)
    np.testing.assert_allclose(v.ravel(), MODEL.jacobian(q_d) @ q_dot_d, atol=1e-12)


def test_controller_is_proportional_to_the_wrapped_error() -> None:
    q = random_configurations(1, seed=6)[0]
    q[5] = np.pi - 0.01  # psi near the wrap
    q_d = q + np.r_[0.05, -0.02, 0.03, 0.02, -0.01, 0.0, 0.04, -0.03, 0.02]
    q_d[5] = -np.pi + 0.01  # 0.02 rad further on, across the wrap
    e_q = configuration_error(q_d, q)
    assert e_q[5] == pytest.approx(0.02)
    meas, ref = measurement_of(MODEL, q), Reference(0.0, q_d, np.zeros(9), np.zeros(9))
    outputs = {}
    for k_q in (0.38, 0.76):
        ctrl = FlyCraneRobustController.from_config(MODEL, {"k_q": k_q})
        outputs[k_q] = ctrl.compute(meas, ref).ravel()
        np.testing.assert_allclose(outputs[k_q], k_q * MODEL.jacobian(q) @ e_q, atol=1e-12)
    np.testing.assert_allclose(outputs[0.76], 2 * outputs[0.38], atol=1e-12)


def test_controller_uses_the_nominal_model() -> None:
    nominal = MODEL.with_cable_length_scale(1.1)
    ctrl = FlyCraneRobustController.from_config(nominal)
    q = random_configurations(1, seed=7)[0]
    meas = measurement_of(MODEL, q)  # the true system has the shipped cables
    q_dot_d = np.full(9, 0.1)
    v = ctrl.compute(meas, Reference(0.0, q, q_dot_d, np.zeros(9)))
    np.testing.assert_allclose(ctrl.configuration(meas), q, atol=1e-12)
    np.testing.assert_allclose(v.ravel(), nominal.jacobian(q) @ q_dot_d, atol=1e-12)


def test_controller_rejects_incomplete_measurements() -> None:
    ctrl = FlyCraneRobustController.from_config(MODEL)
    meas = measurement_of(MODEL, HOME)
    del meas["load_quat"]
    with pytest.raises(ValueError, match="load_quat"):
        ctrl.compute(meas, Reference(0.0, HOME, np.zeros(9), np.zeros(9)))


def test_configuration_and_rates_match_inverse_map_and_jacobian():
    """The closed-form q_dot equals J(q)^-1 v_R, batched and not, on consistent motions."""
    from multilift.configs.schema import load_system_config
    from multilift.envs.models.flycrane import FlyCraneModel, rotation_from_euler

    model = FlyCraneModel.from_config(load_system_config("flycrane"))
    rng = np.random.default_rng(7)
    qs, qds, args = [], [], []
    for _ in range(5):
        q = model.q_home + rng.uniform(-0.2, 0.2, 9)
        q_dot = rng.uniform(-0.5, 0.5, 9)
        rot = rotation_from_euler(q[3:6])
        # Body angular velocity of the Euler rates: R^T dR/dt, by central differences.
        h = 1e-6
        r_plus = rotation_from_euler(q[3:6] + h * q_dot[3:6])
        r_minus = rotation_from_euler(q[3:6] - h * q_dot[3:6])
        skew = rot.T @ (r_plus - r_minus) / (2 * h)
        omega = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
        v_r = (model.jacobian(q) @ q_dot).reshape(3, 3)
        args.append((model.forward_kinematics(q), v_r, q[:3], q_dot[:3], rot, omega))
        qs.append(q)
        qds.append(q_dot)
        q_out, qd_out = model.configuration_and_rates(*args[-1])
        np.testing.assert_allclose(q_out, q, atol=1e-9)
        np.testing.assert_allclose(qd_out, q_dot, atol=1e-6)
    batched = [np.stack([a[k] for a in args]) for k in range(6)]
    q_b, qd_b = model.configuration_and_rates(*batched)
    np.testing.assert_allclose(q_b, np.stack(qs), atol=1e-9)
    np.testing.assert_allclose(qd_b, np.stack(qds), atol=1e-6)
