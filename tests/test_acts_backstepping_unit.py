"""ACTS backstepping outer loop on the nominal model (no simulator)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from multilift.configs.schema import load_system_config
from multilift.controllers.acts_backstepping import (
    ACTSBackstepping,
    BacksteppingGains,
    default_gains,
)
from multilift.envs.models.acts import ACTSModel, state_error
from multilift.envs.models.reference import Reference

pytestmark = pytest.mark.unit

CFG = load_system_config("acts")
MODEL = ACTSModel.from_config(CFG)
HOME = np.concatenate(
    [CFG.home.load_position, np.deg2rad(np.array(CFG.home.cable_angles_deg)).ravel()]
)


def measure(model: ACTSModel, X: np.ndarray, X_dot: np.ndarray) -> dict[str, np.ndarray]:
    """What an exact motion capture reports for the state (X, X_dot)."""
    return {
        "quad_pos": model.quad_positions(X),
        "quad_vel": (model.jacobian_inverse(X) @ X_dot).reshape(3, 3),
        "load_pos": X[:3],
        "load_vel": X_dot[:3],
    }


def hover(X_d: np.ndarray) -> Reference:
    return Reference(time=0.0, pos=X_d, vel=np.zeros(9), acc=np.zeros(9))


def vec(n: int, bound: float) -> st.SearchStrategy[np.ndarray]:
    return arrays(np.float64, n, elements=st.floats(-bound, bound))


# --- gains ----------------------------------------------------------------------------


def test_default_gains_come_from_the_yaml() -> None:
    shipped = default_gains()
    gains = ACTSBackstepping.from_config(MODEL).gains
    assert gains.k_p == (shipped["k_p"]["position"],) * 3 + (shipped["k_p"]["angles"],) * 6
    assert gains.k_d == (shipped["k_d"]["position"],) * 3 + (shipped["k_d"]["angles"],) * 6


def test_default_gains_are_well_damped() -> None:
    gains = ACTSBackstepping.from_config(MODEL).gains
    k_p, k_d = np.array(gains.k_p), np.array(gains.k_d)
    damping = k_d / (2.0 * np.sqrt(k_p))
    assert np.all(damping >= 0.7)
    # At least 5x slower than the onboard attitude loop that turns f^d into a tilt.
    assert np.all(np.sqrt(k_p) <= CFG.quadrotor.attitude_frequency / 5.0)


def test_overrides_merge_over_the_yaml() -> None:
    gains = ACTSBackstepping.from_config(MODEL, {"k_p": 20.0, "k_d": {"angles": [11.0] * 6}}).gains
    assert gains.k_p == (20.0,) * 9
    assert gains.k_d[3:] == (11.0,) * 6
    assert gains.k_d[:3] == ACTSBackstepping.from_config(MODEL).gains.k_d[:3]
    assert BacksteppingGains(k_p=list(range(1, 10)), k_d=1.0).k_p == tuple(range(1, 10))


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ({"k_i": 1.0}, "k_i"),
        ({"k_p": -1.0}, "k_p"),
        ({"k_d": [1.0, 2.0]}, "k_d"),
        ({"k_p": {"angle": 3.0}}, "k_p"),
        ({"k_p": {"position": [1.0, 2.0]}}, "k_p"),
        ({"k_d": "fast"}, "k_d"),
    ],
)
def test_invalid_gains_raise_naming_the_field(override: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        ACTSBackstepping.from_config(MODEL, override)


# --- control law ----------------------------------------------------------------------


@settings(max_examples=50, deadline=None)
@given(vec(9, 0.1), vec(9, 0.5), vec(9, 2.0))
def test_zero_error_gives_the_idm_feed_forward(
    dX: np.ndarray, X_dot: np.ndarray, X_ddot: np.ndarray
) -> None:
    controller = ACTSBackstepping.from_config(MODEL)
    X_d = HOME + dX
    reference = Reference(time=0.0, pos=X_d, vel=X_dot, acc=X_ddot)
    thrust = controller.compute(measure(MODEL, X_d, X_dot), reference)
    np.testing.assert_allclose(thrust, MODEL.inverse_dynamics(X_d, X_dot, X_ddot), atol=1e-9)


@settings(max_examples=50, deadline=None)
@given(vec(9, 0.1), vec(9, 0.3), vec(9, 0.5))
def test_nominal_closed_loop_acceleration_is_the_pd_law(
    e: np.ndarray, X_dot: np.ndarray, e_dot: np.ndarray
) -> None:
    controller = ACTSBackstepping.from_config(MODEL)
    X = HOME
    reference = Reference(time=0.0, pos=X + e, vel=X_dot + e_dot, acc=np.zeros(9))
    thrust = controller.compute(measure(MODEL, X, X_dot), reference)
    gains = controller.gains
    expected = np.array(gains.k_p) * e + np.array(gains.k_d) * e_dot
    np.testing.assert_allclose(MODEL.forward_dynamics(X, X_dot, thrust), expected, atol=1e-9)


def test_azimuth_error_is_wrapped() -> None:
    controller = ACTSBackstepping.from_config(MODEL)
    X = HOME.copy()
    X[5] = np.pi - 0.02  # cable 2 at phi = 180 - 1.1 deg
    X_d = X.copy()
    X_d[5] = -np.pi + 0.01
    measurement = measure(MODEL, X, np.zeros(9))
    thrust = controller.compute(measurement, hover(X_d))
    shifted = X_d.copy()
    shifted[5] += 2.0 * np.pi
    np.testing.assert_allclose(thrust, controller.compute(measurement, hover(shifted)), atol=1e-12)
    acc = MODEL.forward_dynamics(X, np.zeros(9), thrust)
    assert acc[5] == pytest.approx(controller.gains.k_p[5] * 0.03)


def test_bad_inputs_raise() -> None:
    controller = ACTSBackstepping.from_config(MODEL)
    measurement = measure(MODEL, HOME, np.zeros(9))
    with pytest.raises(ValueError, match="load_vel"):
        controller.compute({k: v for k, v in measurement.items() if k != "load_vel"}, hover(HOME))
    with pytest.raises(ValueError, match="shape"):
        controller.compute(measurement, hover(HOME[:6]))
    with pytest.raises(ValueError, match="vel and acc"):
        controller.compute(measurement, Reference(0.0, HOME, np.zeros(6), np.zeros(9)))


def test_is_a_thrust_vector_controller() -> None:
    controller = ACTSBackstepping.from_config(MODEL)
    assert controller.action_level == "thrust_vector"
    thrust = controller.compute(measure(MODEL, HOME, np.zeros(9)), hover(HOME))
    assert thrust.shape == (3, 3)


# --- closed loop on the analytic plant ------------------------------------------------


def fly(
    controller: ACTSBackstepping,
    plant: ACTSModel,
    X0: np.ndarray,
    reference: Reference,
    duration: float,
    dt: float = 0.005,
) -> np.ndarray:
    """RK4 on the plant's rigid-cable dynamics under continuous control; returns X(t)."""

    def rates(state: np.ndarray) -> np.ndarray:
        X, X_dot = state[:9], state[9:]
        thrust = controller.compute(measure(plant, X, X_dot), reference)
        return np.concatenate([X_dot, plant.forward_dynamics(X, X_dot, thrust)])

    state = np.concatenate([X0, np.zeros(9)])
    history = [state[:9]]
    for _ in range(round(duration / dt)):
        k1 = rates(state)
        k2 = rates(state + 0.5 * dt * k1)
        k3 = rates(state + 0.5 * dt * k2)
        k4 = rates(state + dt * k3)
        state = state + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        history.append(state[:9])
    return np.array(history)


def test_nominal_closed_loop_converges_without_overshoot() -> None:
    controller = ACTSBackstepping.from_config(MODEL)
    offset = np.array([0.1, -0.1, 0.1, 0.1, -0.05, 0.1, 0.05, -0.1, 0.05])
    history = fly(controller, MODEL, HOME + offset, hover(HOME), duration=3.0)
    errors = np.array([state_error(HOME, X) for X in history])
    assert np.abs(errors[-1]).max() < 1e-3 * np.abs(offset).max()
    # Critically damped: no coordinate's error changes sign.
    assert np.all(errors * -offset >= -1e-9)


def test_heavier_load_than_modelled_leaves_a_small_bias() -> None:
    controller = ACTSBackstepping.from_config(MODEL)
    plant = dataclasses.replace(MODEL, load_mass=1.1 * MODEL.load_mass)
    history = fly(controller, plant, HOME, hover(HOME), duration=4.0)
    errors = np.array([state_error(HOME, X) for X in history])
    assert np.abs(errors[:, :3]).max() < 0.03
    assert np.abs(errors[-1] - errors[-2]).max() < 1e-6  # settled
