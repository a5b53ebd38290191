"""ACTS-v1 against the Gymnasium and stable-baselines3 API checkers and dm_control's suite list.

Covers: the env checkers at every action level and fidelity, observations in the space,
reward == sum of the ``reward_*`` terms, seeded determinism (same seed and actions give
the same trajectory bit for bit; other seeds differ), observations that share no memory,
no constant observation elements, and crash (terminated) versus time limit (truncated).
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import multilift  # noqa: F401  (registers the ids)
from multilift.envs.core.termination import termination_code

pytestmark = pytest.mark.integration

ENV_ID = "multilift/ACTS-v1"
COMBOS = [
    ("rigid_body", "thrust_vector"),
    ("rigid_body", "acceleration"),
    ("rigid_body", "velocity"),
    ("rigid_body", "rotor"),
    ("ideal_thrust", "thrust_vector"),
    ("ideal_thrust", "acceleration"),
    ("ideal_thrust", "velocity"),
]
#: A trigonometric task that moves every coordinate, so no reference entry is constant.
MOVING_TASK = {
    "base": "trig-200hz",
    "control_rate_hz": 100,
    "task": {
        "amplitude": [0.3, 0.3, 0.1, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0],
        "frequency_hz": [0.5, 0.5, 0.7, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5],
    },
}


def make(**kwargs):
    kwargs.setdefault("compute_capacity_margin", False)
    return gym.make(ENV_ID, **kwargs)


def hover_action(env) -> np.ndarray:
    """Normalised action holding the static thrusts of the present configuration."""
    u = env.unwrapped
    if u.action_level in ("acceleration", "velocity"):
        return np.zeros(u.action_space.shape)  # hold still; the onboard loop does the rest
    state = u.physical_state()
    dirs = u.truth.cable_directions(state["quad_pos"], state["load_pos"])
    thrust = u.truth.thrust_vectors(u.truth.static_tensions(dirs), dirs)
    if u.action_level == "rotor":
        per_rotor = np.linalg.norm(thrust, axis=1, keepdims=True) / 4.0
        return u.action_map.to_normalized(np.repeat(per_rotor, 4, axis=1))
    return u.action_map.to_normalized(thrust)


@pytest.mark.parametrize(("fidelity", "level"), COMBOS)
def test_env_checkers_pass(fidelity: str, level: str) -> None:
    env = make(fidelity=fidelity, action_level=level)
    with warnings.catch_warnings():
        # Unbounded Box observations are deliberate (as Gymnasium's MuJoCo envs).
        warnings.filterwarnings("ignore", message=".*Box observation space (min|max)imum")
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)
    env.close()


@pytest.mark.parametrize(("fidelity", "level"), COMBOS)
def test_observation_in_space_and_reward_is_sum_of_terms(fidelity: str, level: str) -> None:
    env = make(fidelity=fidelity, action_level=level)
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    rng = np.random.default_rng(0)
    base = hover_action(env)
    for _ in range(20):
        action = np.clip(base + rng.uniform(-0.2, 0.2, base.shape), -1, 1).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        assert env.observation_space.contains(obs)
        terms = {k: v for k, v in info.items() if k.startswith("reward_")}
        assert set(terms) >= {"reward_alive", "reward_position", "reward_angle", "reward_effort"}
        assert reward == pytest.approx(sum(terms.values()), abs=1e-12)
        if terminated or truncated:
            break
    env.close()


def test_coarse_kernels_follow_their_errors() -> None:
    """Each coarse term is its weight times exp(-(e/w)^2) of the error ``info`` reports."""
    weights = {"alive": 0.2, "position": 0.2, "position_coarse": 0.2, "angle": 0.1,
               "angle_coarse": 0.2, "effort": 0.1}
    widths = {"position_coarse_m": 0.2, "angle_coarse_rad": 0.4}
    env = make(action_level="velocity", action_scale=0.05, reward_weights=weights,
               reward_widths=widths)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(30):
        _, reward, terminated, _, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        assert info["reward_angle_coarse"] == pytest.approx(
            0.2 * np.exp(-(info["angle_error_rad"] / 0.4) ** 2), rel=1e-12)
        assert info["reward_position_coarse"] == pytest.approx(
            0.2 * np.exp(-(info["position_error_m"] / 0.2) ** 2), rel=1e-12)
        assert 0.0 < info["reward_angle_coarse"] <= 0.2 and not terminated
    assert info["angle_error_rad"] > 0.0
    env.close()


def rollout(env, seed: int, steps: int = 50) -> tuple[list[dict], list[np.ndarray]]:
    """Physical states and observations under a fixed (seeded) action sequence."""
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(1234)
    base = hover_action(env)
    states, observations = [env.unwrapped.physical_state()], [obs]
    for _ in range(steps):
        action = np.clip(base + rng.uniform(-0.1, 0.1, base.shape), -1, 1)
        obs, _, terminated, truncated, _ = env.step(action)
        states.append(env.unwrapped.physical_state())
        observations.append(obs)
        assert not (terminated or truncated)
    return states, observations


def same_trajectory(a: list[dict], b: list[dict]) -> bool:
    return len(a) == len(b) and all(
        sa.keys() == sb.keys() and all(np.array_equal(sa[k], sb[k]) for k in sa)
        for sa, sb in zip(a, b, strict=True)
    )


@pytest.mark.parametrize("fidelity", ["rigid_body", "ideal_thrust"])
@pytest.mark.parametrize("scenario", ["acts/hover", "acts/trig-50hz-noise"])
def test_seeded_determinism(fidelity: str, scenario: str) -> None:
    # Two separate envs, and one env reset twice: the same seed gives the same episode.
    env_a = make(fidelity=fidelity, scenario=scenario)
    env_b = make(fidelity=fidelity, scenario=scenario)
    states_a, obs_a = rollout(env_a, seed=7)
    states_b, obs_b = rollout(env_b, seed=7)
    assert same_trajectory(states_a, states_b)
    assert all(np.array_equal(x, y) for x, y in zip(obs_a, obs_b, strict=True))
    states_again, _ = rollout(env_a, seed=7)
    assert same_trajectory(states_a, states_again)
    # Another seed draws other random numbers: the initial state (hover: +-2 cm, +-2 deg)
    # or, where the task starts exactly at its reference, the measurement noise.
    states_c, obs_c = rollout(env_b, seed=8)
    assert not all(np.array_equal(x, y) for x, y in zip(obs_a, obs_c, strict=True))
    if env_a.unwrapped.scenario.task.initial_noise is None:
        assert not np.array_equal(states_a[0]["load_pos"], states_c[0]["load_pos"])
        assert not same_trajectory(states_a, states_c)


def test_observations_do_not_share_memory() -> None:
    env = make()
    obs0, _ = env.reset(seed=0)
    action = hover_action(env)
    obs1, *_ = env.step(action)
    obs2, *_ = env.step(action)
    assert not np.shares_memory(obs0, obs1)
    assert not np.shares_memory(obs1, obs2)
    # Nor with the simulation: writing into what the env returned changes nothing in it.
    u = env.unwrapped
    state = u.physical_state()
    qpos = u.data.qpos.copy()
    for value in state.values():
        value[...] = 123.0
    obs2[:] = 123.0
    assert np.array_equal(u.data.qpos, qpos)
    assert not np.array_equal(u.physical_state()["quad_pos"], state["quad_pos"])
    for value in u.measurement().values():
        assert not np.shares_memory(value, u.data.sensordata)


def test_no_constant_observation_elements() -> None:
    env = make(fidelity="rigid_body", scenario=MOVING_TASK)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    base = hover_action(env)
    observations = [obs]
    for _ in range(40):
        obs, _, terminated, truncated, _ = env.step(
            np.clip(base + rng.uniform(-0.2, 0.2, base.shape), -1, 1)
        )
        observations.append(obs)
        assert not (terminated or truncated)
    spread = np.ptp(np.array(observations), axis=0)
    assert np.all(spread > 0), f"constant observation elements at {np.flatnonzero(spread == 0)}"


def test_initial_state_is_randomised() -> None:
    env = make()
    starts = [env.reset(seed=s)[0] for s in range(3)]
    assert not np.array_equal(starts[0], starts[1])
    assert not np.array_equal(starts[1], starts[2])


@pytest.mark.parametrize("fidelity", ["rigid_body", "ideal_thrust"])
def test_crash_terminates_without_truncation(fidelity: str) -> None:
    env = make(fidelity=fidelity)
    env.reset(seed=0)
    zero_thrust = -np.ones(env.action_space.shape)  # f_z = 0 at the thrust_vector level
    for _ in range(300):
        _, reward, terminated, truncated, info = env.step(zero_thrust)
        if terminated or truncated:
            break
    assert terminated and not truncated
    assert info["contact_load_ground"] or info["contact_quad_ground"]
    assert info["termination_code"] == termination_code(info["termination"]) > 1
    assert info["reward_alive"] == 0.0
    assert env.unwrapped.data.time < env.unwrapped.scenario.task.duration_s


@pytest.mark.parametrize("fidelity", ["rigid_body", "ideal_thrust"])
def test_time_limit_truncates_without_termination(fidelity: str) -> None:
    env = make(
        fidelity=fidelity, scenario={"base": "hover", "task": {"kind": "hover", "duration_s": 0.2}}
    )
    env.reset(seed=0)
    action = hover_action(env)
    dt = env.unwrapped.dt
    flags = []
    for _ in range(100):
        _, _, terminated, truncated, _ = env.step(action)
        flags.append((terminated, truncated))
        if terminated or truncated:
            break
    assert flags[-1] == (False, True)
    assert len(flags) == round(0.2 / dt)
    assert all(f == (False, False) for f in flags[:-1])
