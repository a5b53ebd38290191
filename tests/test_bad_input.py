"""Bad input raises a clear error naming the field; property tests of the action map."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import multilift  # noqa: F401  (registers the ids)
from multilift.configs.schema import load_system_config
from multilift.envs.core.action_map import ACTION_LEVELS, ActionMap
from multilift.envs.sim.simulation import CableSimulation

pytestmark = pytest.mark.unit

ENV_ID = "multilift/ACTS-v1"
CFG = load_system_config("acts")


def make(**kwargs):
    return gym.make(ENV_ID, compute_capacity_margin=False, **kwargs)


def cables(count: int) -> list[dict]:
    return [{"quadrotor": j % 3, "length": 1.0} for j in range(count)]


@pytest.fixture(scope="module")
def env():
    e = make()
    e.reset(seed=0)
    return e


# ---------------------------------------------------------------------------- actions
@pytest.mark.parametrize("shape", [(8,), (10,), (3, 3), (1, 9), ()])
def test_wrong_action_shape(env, shape: tuple[int, ...]) -> None:
    with pytest.raises(ValueError, match=r"action shape .* must be \(9,\)"):
        env.step(np.zeros(shape))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action(env, bad: float) -> None:
    action = np.zeros(9)
    action[4] = bad
    with pytest.raises(ValueError, match="action contains NaN or inf"):
        env.step(action)


# ---------------------------------------------------------------------------- env kwargs
@pytest.mark.parametrize("mass", [-1.0, 0.0, float("nan"), float("inf")])
def test_bad_payload_mass(mass: float) -> None:
    with pytest.raises(ValueError, match="payload_mass"):
        make(payload_mass=mass)


@pytest.mark.parametrize("length", [0.0, -1.0, float("nan")])
def test_bad_cable_length(length: float) -> None:
    with pytest.raises(ValueError, match="cable_length"):
        make(cable_length=length)


@pytest.mark.parametrize("count", [2, 7])
def test_cable_count_outside_n_to_2n(count: int) -> None:
    with pytest.raises(ValueError, match=rf"cables: count {count} must lie in n\.\.2n"):
        make(config={"cables": cables(count)})


def test_zero_cable_length_in_config() -> None:
    bad = cables(3)
    bad[1]["length"] = 0.0
    with pytest.raises(ValueError, match=r"cables\.1\.length"):
        make(config={"cables": bad})


def test_unknown_config_key() -> None:
    with pytest.raises(ValueError, match=r"quadrotor\.masss"):
        make(config={"quadrotor": {"masss": 1}})


def test_unknown_top_level_config_key() -> None:
    with pytest.raises(ValueError, match="payload"):
        make(config={"payload": {"mass": 1}})


def test_unknown_env_kwarg() -> None:
    with pytest.raises(TypeError, match="payload_masss"):
        make(payload_masss=1.0)


@pytest.mark.parametrize("rate", [70.0, 1200.0, 0.0, -100.0, float("nan")])
def test_control_rate_must_divide_physics_rate(rate: float) -> None:
    with pytest.raises(ValueError, match="control_rate_hz"):
        make(control_rate_hz=rate)


@pytest.mark.parametrize("rate", [600.0, 200.0, 150.0, 100.0, 50.0, 30.0])
def test_control_rates_of_the_papers_are_accepted(rate: float) -> None:
    env = make(control_rate_hz=rate)
    assert env.unwrapped.dt == pytest.approx(1.0 / rate)


@pytest.mark.parametrize("name", ["acts/nope", "flycrane/hover", "hover"])
def test_unknown_scenario(name: str) -> None:
    with pytest.raises(ValueError, match="scenario"):
        make(scenario=name)


def test_unknown_scenario_base_and_field() -> None:
    with pytest.raises(ValueError, match=r"scenario\.base"):
        make(scenario={"base": "nope"})
    with pytest.raises(ValueError, match=r"task\.duration_s"):
        make(scenario={"base": "hover", "task": {"kind": "hover", "duration_s": -1.0}})


def test_invalid_fidelity() -> None:
    with pytest.raises(ValueError, match="fidelity"):
        make(fidelity="rigid")


def test_invalid_action_level() -> None:
    with pytest.raises(ValueError, match="action_level"):
        make(action_level="torque")


def test_rotor_level_needs_rigid_body() -> None:
    with pytest.raises(ValueError, match="action_level='rotor' needs fidelity='rigid_body'"):
        make(action_level="rotor", fidelity="ideal_thrust")


def test_invalid_reward_weight_and_render_mode() -> None:
    with pytest.raises(ValueError, match="reward_weights"):
        make(reward_weights={"tracking": 1.0})
    with (
        pytest.warns(UserWarning, match="render_mode"),
        pytest.raises(ValueError, match="render_mode"),
    ):
        gym.make(ENV_ID, render_mode="video")


def test_simulation_rejects_bad_rate_directly() -> None:
    with pytest.raises(ValueError, match="control_rate_hz"):
        CableSimulation(
            CFG, np.zeros((3, 3)), np.zeros(3), np.array([1.0, 0, 0, 0]), control_rate_hz=0.0
        )


# ---------------------------------------------------------------------------- properties
@st.composite
def level_and_action(draw: st.DrawFn) -> tuple[str, np.ndarray]:
    level = draw(st.sampled_from(ACTION_LEVELS))
    width = 4 if level == "rotor" else 3
    action = draw(arrays(np.float64, CFG.n_quadrotors * width, elements=st.floats(-1.0, 1.0)))
    return level, action


@settings(max_examples=200, deadline=None)
@given(level_and_action())
def test_action_map_round_trip(case: tuple[str, np.ndarray]) -> None:
    level, action = case
    amap = ActionMap(level, CFG.quadrotor, CFG.n_quadrotors)
    physical = amap.to_physical(action)
    assert physical.shape == (CFG.n_quadrotors, amap.width)
    np.testing.assert_allclose(amap.to_normalized(physical), action, atol=1e-12)
    np.testing.assert_allclose(amap.to_physical(amap.to_normalized(physical)), physical, atol=1e-9)
    q = CFG.quadrotor
    if level == "thrust_vector":  # documented ranges of the level
        assert np.all(physical[:, 2] >= -1e-12) and np.all(physical[:, 2] <= q.max_thrust)
        assert np.all(np.abs(physical[:, :2]) <= q.max_thrust)
    elif level == "rotor":
        assert np.all(physical >= -1e-12) and np.all(physical <= q.max_thrust / 4 + 1e-12)
    elif level == "acceleration":
        assert np.all(np.abs(physical) <= q.max_acceleration)
    else:
        assert np.all(np.abs(physical) <= q.max_velocity)


def test_action_map_end_points() -> None:
    amap = ActionMap("thrust_vector", CFG.quadrotor, 1)
    np.testing.assert_allclose(amap.to_physical(np.array([0.0, 0.0, -1.0])), [[0, 0, 0]])
    np.testing.assert_allclose(amap.to_physical(np.array([1.0, -1.0, 1.0])), [[18.0, -18.0, 18.0]])
    rotor = ActionMap("rotor", CFG.quadrotor, 1)
    np.testing.assert_allclose(rotor.to_physical(np.ones(4)), [[4.5] * 4])
    with pytest.raises(ValueError, match="action_level"):
        ActionMap("torque", CFG.quadrotor, 1)


negative = st.floats(max_value=0.0, allow_nan=False)


@settings(max_examples=100, deadline=None)
@given(part=st.sampled_from(["quadrotor", "load"]), mass=negative)
def test_config_rejects_non_positive_masses(part: str, mass: float) -> None:
    with pytest.raises(ValueError, match=rf"{part}\.mass"):
        load_system_config("acts", {part: {"mass": mass}})


@settings(max_examples=50, deadline=None)
@given(mass=negative)
def test_env_rejects_non_positive_payload_mass(mass: float) -> None:
    with pytest.raises(ValueError, match="payload_mass"):
        make(payload_mass=mass)
    with pytest.raises(ValueError, match=r"load\.mass"):
        load_system_config("acts", load={"mass": mass})
