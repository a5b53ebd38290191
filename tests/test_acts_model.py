"""ACTS kinematic and dynamic model against finite differences and Newton's laws."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from multilift.configs.schema import load_system_config
from multilift.envs.models.acts import (
    ACTSModel,
    cable_angles,
    state_error,
    unit_vectors,
)
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.rotations import wrap_angle

pytestmark = pytest.mark.unit

CFG = load_system_config("acts")
MODEL = ACTSModel.from_config(CFG)


def home_state() -> np.ndarray:
    angles = np.deg2rad(np.array(CFG.home.cable_angles_deg)).ravel()
    return np.concatenate([CFG.home.load_position, angles])


def vec(n: int, bound: float) -> st.SearchStrategy[np.ndarray]:
    return arrays(np.float64, n, elements=st.floats(-bound, bound))


@st.composite
def regular_states(draw: st.DrawFn) -> np.ndarray:
    """Non-singular X: azimuths spread around 0, 120, 240 deg, theta in 17-69 deg."""
    x_p = draw(vec(3, 2.0))
    phi = np.array([0.0, 2.0, 4.0]) * np.pi / 3 + draw(vec(3, 0.5))
    theta = draw(arrays(np.float64, 3, elements=st.floats(0.3, 1.2)))
    return np.concatenate([x_p, np.stack([phi, theta], axis=1).ravel()])


def newton_accelerations(
    model: ACTSModel,
    X: np.ndarray,
    X_dot: np.ndarray,
    thrust: np.ndarray,
    w_e: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Oracle: point masses and rigid cables, solved for (xdd_Q, xdd_p, t) directly.

    m_i xdd_i = f_i + m_i g - t_i u_i, m_p xdd_p = m_p g + sum t_i u_i + w_e and the
    cable constraint u_i . (xdd_i - xdd_p) = -|rdot_i|^2 / l_i (second derivative of
    |x_i - x_p|^2 = l_i^2).
    """
    x_q = model.quad_positions(X)
    v_q = (model.jacobian_inverse(X) @ X_dot).reshape(3, 3)
    u = (x_q - X[:3]) / model.lengths[:, None]
    rel_vel = v_q - X_dot[:3]
    A, rhs = np.zeros((15, 15)), np.zeros(15)
    for i in range(3):
        q = slice(3 * i, 3 * i + 3)
        A[q, q] = model.quad_mass[i] * np.eye(3)
        A[q, 12 + i] = u[i]
        rhs[q] = thrust[i] + model.quad_mass[i] * model.g_vec
        A[9:12, 12 + i] = -u[i]
        A[12 + i, q] = u[i]
        A[12 + i, 9:12] = -u[i]
        rhs[12 + i] = -rel_vel[i] @ rel_vel[i] / model.lengths[i]
    A[9:12, 9:12] = model.load_mass * np.eye(3)
    rhs[9:12] = model.load_mass * model.g_vec + w_e
    sol = np.linalg.solve(A, rhs)
    return sol[:9], sol[9:12], sol[12:]


# --- construction ---------------------------------------------------------------------


def test_from_config_reads_prototype_values() -> None:
    np.testing.assert_allclose(MODEL.quad_mass, [1.05] * 3)
    np.testing.assert_allclose(MODEL.lengths, [1.0] * 3)
    assert MODEL.load_mass == pytest.approx(0.65)
    assert MODEL.gravity == pytest.approx(9.81)


def test_from_cable_model_orders_lengths_by_quadrotor() -> None:
    cables = [
        {"quadrotor": 2, "length": 1.3},
        {"quadrotor": 0, "length": 1.1},
        {"quadrotor": 1, "length": 1.2},
    ]
    cfg = load_system_config("acts", cables=cables)
    np.testing.assert_allclose(ACTSModel.from_config(cfg).lengths, [1.1, 1.2, 1.3])


def test_from_config_rejects_other_systems() -> None:
    six = [{"quadrotor": i // 2, "length": 1.0} for i in range(6)]
    with pytest.raises(ValueError, match="3 cables"):
        angles = [[60 * j, 40] for j in range(6)]  # distinct: one direction per cable
        cfg = load_system_config("acts", cables=six, home={"cable_angles_deg": angles})
        ACTSModel.from_config(cfg)
    with pytest.raises(ValueError, match="point-mass"):
        ACTSModel.from_config(load_system_config("acts", load={"type": "rigid_body"}))


def test_constructor_rejects_bad_parameters() -> None:
    with pytest.raises(ValueError, match="lengths"):
        ACTSModel(quad_mass=[1.0] * 3, lengths=[1.0, -1.0, 1.0], load_mass=1.0, gravity=9.81)
    with pytest.raises(ValueError, match="quad_mass"):
        ACTSModel(quad_mass=[1.0] * 2, lengths=[1.0] * 3, load_mass=1.0, gravity=9.81)
    with pytest.raises(ValueError, match="load_mass"):
        ACTSModel(quad_mass=[1.0] * 3, lengths=[1.0] * 3, load_mass=0.0, gravity=9.81)


# --- geometry -------------------------------------------------------------------------


def test_home_geometry() -> None:
    X = home_state()
    x_q = MODEL.quad_positions(X)
    np.testing.assert_allclose(np.linalg.norm(x_q - X[:3], axis=1), MODEL.lengths)
    np.testing.assert_allclose(x_q[:, 2], 1.0 + np.cos(np.deg2rad(40.0)))
    np.testing.assert_allclose(x_q[0], [np.sin(np.deg2rad(40.0)), 0.0, x_q[0, 2]], atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(regular_states())
def test_geometry_round_trips(X: np.ndarray) -> None:
    u = unit_vectors(X[3:])
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0)
    x_q = MODEL.quad_positions(X)
    np.testing.assert_allclose(
        state_error(np.r_[X[:3], cable_angles(x_q, X[:3])], X), 0.0, atol=1e-12
    )
    np.testing.assert_allclose(MODEL.direct_geometric_model(x_q), X[:3], atol=1e-9)


def test_wrap_angle_range() -> None:
    np.testing.assert_allclose(
        wrap_angle([np.pi, -np.pi, 3 * np.pi, 0.5, -4.0]),
        [np.pi, np.pi, np.pi, 0.5, 2 * np.pi - 4.0],
    )


def test_state_error_wraps_azimuth_only() -> None:
    X_d = np.r_[0.0, 0.0, 1.0, np.pi - 0.01, 0.5, 0.0, 0.5, 0.0, 0.5]
    X = np.r_[0.0, 0.0, 1.0, -np.pi + 0.01, 0.5 - 2 * np.pi, 0.0, 0.5, 0.0, 0.5]
    e = state_error(X_d, X)
    assert e[3] == pytest.approx(-0.02)
    assert e[4] == pytest.approx(2 * np.pi)


def test_dgm_errors() -> None:
    x_q = MODEL.quad_positions(home_state())
    with pytest.raises(ValueError, match="do not meet"):
        MODEL.direct_geometric_model(3.0 * x_q)
    collinear = np.array([[0.0, 0.0, 2.0], [0.5, 0.0, 2.0], [1.0, 0.0, 2.0]])
    with pytest.raises(ValueError, match="collinear"):
        MODEL.direct_geometric_model(collinear)
    vertical = np.array([[0.0, 0.0, 2.0], [0.5, 0.0, 2.0], [0.0, 0.0, 2.5]])
    with pytest.raises(ValueError, match="vertical"):
        MODEL.direct_geometric_model(vertical)
    with pytest.raises(ValueError, match="shape"):
        MODEL.direct_geometric_model(x_q[:2])


# --- kinematics -----------------------------------------------------------------------


@settings(max_examples=50, deadline=None)
@given(regular_states())
def test_jacobian_matches_central_differences(X: np.ndarray) -> None:
    h = 1e-6
    fd = np.column_stack(
        [
            (MODEL.quad_positions(X + h * e) - MODEL.quad_positions(X - h * e)).ravel() / (2 * h)
            for e in np.eye(9)
        ]
    )
    np.testing.assert_allclose(MODEL.jacobian_inverse(X), fd, rtol=1e-6, atol=1e-8)
    J = MODEL.jacobian(X)
    np.testing.assert_allclose(J, np.linalg.inv(fd), rtol=1e-6, atol=1e-6 * np.abs(J).max())
    np.testing.assert_allclose(J @ MODEL.jacobian_inverse(X), np.eye(9), atol=1e-10)


def trajectory(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A smooth X(t) around home, with its exact first and second derivatives."""
    amp = np.array([0.3, -0.2, 0.1, 0.4, 0.2, -0.3, 0.15, 0.25, -0.1])
    omega = np.array([1.1, 0.7, 1.3, 2.0, 1.7, 0.9, 1.5, 1.2, 2.2])
    phase = np.linspace(0.0, 2.0, 9)
    s = np.sin(omega * t + phase)
    c = np.cos(omega * t + phase)
    return home_state() + amp * s, amp * omega * c, -amp * omega**2 * s


@pytest.mark.parametrize("t", [0.0, 0.4, 1.3, 2.7])
def test_b_and_c_match_finite_differences_along_trajectory(t: float) -> None:
    def quad_vel(tau: float) -> np.ndarray:
        X, X_dot, _ = trajectory(tau)
        return MODEL.jacobian_inverse(X) @ X_dot

    h = 1e-5
    quad_acc = (quad_vel(t + h) - quad_vel(t - h)) / (2 * h)
    X, X_dot, X_ddot = trajectory(t)
    np.testing.assert_allclose(
        MODEL.jacobian_inverse(X) @ X_ddot + MODEL.c(X, X_dot), quad_acc, atol=1e-8
    )
    np.testing.assert_allclose(MODEL.jacobian(X) @ quad_acc + MODEL.b(X, X_dot), X_ddot, atol=1e-7)


@settings(max_examples=100, deadline=None)
@given(regular_states(), vec(9, 1.0))
def test_state_from_positions_matches_jacobian(X: np.ndarray, X_dot: np.ndarray) -> None:
    quad_vel = (MODEL.jacobian_inverse(X) @ X_dot).reshape(3, 3)
    X_m, X_dot_m = MODEL.state_from_positions(MODEL.quad_positions(X), quad_vel, X[:3], X_dot[:3])
    np.testing.assert_allclose(state_error(X_m, X), 0.0, atol=1e-12)
    np.testing.assert_allclose(X_dot_m, X_dot, atol=1e-9)
    np.testing.assert_allclose(MODEL.jacobian(X) @ quad_vel.ravel(), X_dot, atol=1e-9)


def test_singular_configurations_raise() -> None:
    vertical = home_state()
    vertical[4] = 0.0
    with pytest.raises(ValueError, match=r"cable\(s\) \[1\] vertical"):
        MODEL.jacobian(vertical)
    x_q = MODEL.quad_positions(vertical)
    with pytest.raises(ValueError, match="vertical"):
        MODEL.state_from_positions(x_q, np.zeros((3, 3)), vertical[:3], np.zeros(3))
    coplanar = home_state()
    coplanar[4::2] = np.pi / 2
    with pytest.raises(ValueError, match="coplanar"):
        MODEL.jacobian(coplanar)
    with pytest.raises(ValueError, match="coplanar"):
        MODEL.tensions(coplanar, np.zeros(9))
    with pytest.raises(ValueError, match="coplanar"):
        MODEL.inverse_dynamics(coplanar, np.zeros(9), np.zeros(9))
    with pytest.raises(ValueError, match="shape"):
        MODEL.jacobian(np.zeros(6))


# --- dynamics -------------------------------------------------------------------------


def test_static_idm_holds_the_total_weight() -> None:
    X = home_state()
    thrust = MODEL.inverse_dynamics(X, np.zeros(9), np.zeros(9))
    weight = (3 * 1.05 + 0.65) * 9.81
    np.testing.assert_allclose(thrust.sum(axis=0), [0.0, 0.0, weight], atol=1e-12)
    cable_model = CableSystemModel.from_config(CFG)
    u = unit_vectors(X[3:])
    expected = cable_model.thrust_vectors(cable_model.static_tensions(u), u)
    np.testing.assert_allclose(thrust, expected, atol=1e-12)


def test_dynamics_terms_compose_the_paper_matrices() -> None:
    X, X_dot, _ = trajectory(0.8)
    w_e = np.array([0.3, -0.2, 0.5])
    D, G_total = MODEL.dynamics_terms(X, X_dot, w_e)
    M_Q = MODEL.quad_mass_matrix
    np.testing.assert_allclose(
        D, M_Q @ MODEL.jacobian_inverse(X) + MODEL.tension_acceleration_matrix(X)
    )
    # The paper's G = M_Q([g; g; g] + J^{-1} b); f = D Xdd - G - T_g.
    G_seed = M_Q @ (np.tile(MODEL.g_vec, 3) + MODEL.jacobian_inverse(X) @ MODEL.b(X, X_dot))
    np.testing.assert_allclose(G_total, -G_seed - MODEL.tension_gravity_term(X, w_e), atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(regular_states(), vec(9, 1.0), vec(9, 3.0), vec(3, 2.0))
def test_idm_agrees_with_newton(
    X: np.ndarray, X_dot: np.ndarray, X_ddot: np.ndarray, w_e: np.ndarray
) -> None:
    thrust = MODEL.inverse_dynamics(X, X_dot, X_ddot, external_force=w_e)
    quad_acc, load_acc, tensions = newton_accelerations(MODEL, X, X_dot, thrust, w_e)
    expected = MODEL.jacobian_inverse(X) @ X_ddot + MODEL.c(X, X_dot)
    np.testing.assert_allclose(quad_acc, expected, atol=1e-8)
    np.testing.assert_allclose(load_acc, X_ddot[:3], atol=1e-8)
    np.testing.assert_allclose(tensions, MODEL.tensions(X, X_ddot, w_e), atol=1e-8)
    np.testing.assert_allclose(
        MODEL.forward_dynamics(X, X_dot, thrust, external_force=w_e), X_ddot, atol=1e-8
    )


def test_tensions_balance_the_load() -> None:
    X = home_state()
    t = MODEL.tensions(X, np.zeros(9))
    np.testing.assert_allclose(unit_vectors(X[3:]).T @ t, [0.0, 0.0, 0.65 * 9.81], atol=1e-12)
    np.testing.assert_allclose(t, 0.65 * 9.81 / (3 * np.cos(np.deg2rad(40.0))))
