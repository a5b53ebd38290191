"""Property tests (hypothesis) of the env contract, for every env id.

Over env keyword arguments, configs and action sequences: an input is either refused
with a ``ValueError``/``TypeError`` naming the argument or field, or the env honours the
contract: observations in the observation space (shape, float32, finite), rewards finite
in [0, 1], boolean ``terminated``/``truncated`` with ``info["termination"]`` set exactly
when the episode ends, and a ``reset`` that recovers after any end. A config the schema
accepts starts without contact. Examples are few (each builds or steps MuJoCo envs).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import multilift  # noqa: F401  (registers the ids)
from multilift.configs.schema import load_system_config

ENV_IDS = ("multilift/ACTS-v1", "multilift/FlyCrane-v1", "multilift/FPR-v1")
SYSTEM = {"multilift/ACTS-v1": "acts", "multilift/FlyCrane-v1": "flycrane",
          "multilift/FPR-v1": "fpr"}
FAST = settings(max_examples=15, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

finite = st.floats(allow_nan=False, allow_infinity=False)
anything_numeric = st.one_of(
    st.floats(), st.integers(-10, 1000), st.booleans(), st.text(max_size=4), st.none())


def check_contract(env: gym.Env, obs: np.ndarray) -> None:
    space = env.observation_space
    assert obs.shape == space.shape and obs.dtype == np.float32 == space.dtype
    assert np.all(np.isfinite(obs)), obs
    assert space.contains(obs), obs[~((obs >= space.low) & (obs <= space.high))]


def step_checked(env: gym.Env, action: np.ndarray) -> bool:
    """One step under the contract; True when the episode ended."""
    obs, reward, terminated, truncated, info = env.step(action)
    check_contract(env, obs)
    assert isinstance(reward, float) and np.isfinite(reward) and 0.0 <= reward <= 1.0
    assert isinstance(terminated, bool) and isinstance(truncated, bool)
    ended = terminated or truncated
    assert (info["termination"] is not None) == ended, info["termination"]
    if terminated:
        assert info["termination"] in ("diverged", "tracking_error") or info[
            "termination"].startswith("crash:")
    if truncated and not terminated:
        assert info["termination"] == "time_limit"
    return ended


# ---------------------------------------------------------------------------- kwargs
KWARGS = st.fixed_dictionaries({}, optional={
    "payload_mass": anything_numeric,
    "control_rate_hz": st.one_of(st.sampled_from([30, 50, 100.0, 150, 200, 600]),
                                 anything_numeric),
    "cable_length": st.one_of(st.floats(0.3, 3.0), anything_numeric),
    "action_level": st.one_of(st.sampled_from(["thrust_vector", "acceleration", "velocity",
                                               "rotor"]), st.text(max_size=5), st.none()),
    "fidelity": st.one_of(st.sampled_from(["rigid_body", "ideal_thrust"]), st.text(max_size=4)),
    "action_scale": st.one_of(st.floats(0.01, 1.0), anything_numeric),
    "integral_time_constant_s": st.one_of(st.floats(0.1, 10.0), anything_numeric),
    "compute_capacity_margin": st.one_of(st.booleans(), anything_numeric),
})


@pytest.mark.parametrize("env_id", ENV_IDS)
@FAST
@given(kwargs=KWARGS, seed=st.integers(0, 2**31 - 1))
def test_env_kwargs_refused_by_name_or_honoured(env_id, kwargs, seed) -> None:
    kwargs = {"compute_capacity_margin": False, **kwargs}
    try:
        env = gym.make(env_id, **kwargs)
    except (ValueError, TypeError) as err:
        # Bad combinations (rotor at ideal_thrust) name a field as well.
        assert any(name in str(err) for name in kwargs), (kwargs, err)
        return
    obs, _ = env.reset(seed=seed)
    check_contract(env, obs)
    rng = np.random.default_rng(seed)
    for _ in range(5):
        if step_checked(env, rng.uniform(-1, 1, env.action_space.shape)):
            break
    env.close()


# ---------------------------------------------------------------------------- configs
def mostly(good: st.SearchStrategy, bad: st.SearchStrategy) -> st.SearchStrategy:
    """``good`` nine times in ten, else ``bad``."""
    return st.integers(0, 9).flatmap(lambda k: bad if k == 0 else good)


@st.composite
def acts_configs(draw) -> dict:
    return {
        "cables": [{"quadrotor": i, "length": draw(st.floats(0.02, 25.0))} for i in range(3)],
        "home": {"load_position": [0.0, 0.0, draw(st.floats(0.0, 3.0))],
                 "cable_angles_deg": [[120.0 * i + draw(st.floats(-60, 60)),
                                       draw(st.floats(0, 100))] for i in range(3)]},
        "quadrotor": {"radius": draw(st.floats(0.05, 0.6)),
                      "mass": draw(mostly(st.floats(0.1, 3.0), anything_numeric))},
        "load": {"mass": draw(mostly(st.floats(0.05, 2.0), anything_numeric))},
    }


@st.composite
def flycrane_configs(draw) -> dict:
    base = load_system_config("flycrane").model_dump()
    common = draw(st.floats(0.02, 4.0))
    lengths = [common + d for d in draw(st.lists(st.floats(-0.1, 0.1), min_size=6,
                                                 max_size=6))]
    cables = [{**c, "length": length} for c, length in zip(base["cables"], lengths,
                                                            strict=True)]
    return {
        "cables": cables,
        "home": {"load_position": [0.0, 0.0, draw(st.floats(0.0, 3.0))],
                 "alpha_deg": draw(st.lists(st.floats(-10, 190), min_size=3, max_size=3)),
                 "load_euler_deg": [draw(st.floats(-30, 30)), draw(st.floats(-30, 30)), 0.0]},
        "quadrotor": {"radius": draw(st.floats(0.05, 0.6))},
    }


@pytest.mark.parametrize(("env_id", "configs"), [("multilift/ACTS-v1", acts_configs()),
                                                 ("multilift/FlyCrane-v1", flycrane_configs())])
@FAST
@given(data=st.data())
def test_accepted_configs_start_without_contact(env_id, configs, data) -> None:
    config = data.draw(configs)
    try:
        load_system_config(SYSTEM[env_id], config)
    except ValueError as err:
        assert str(err).startswith("invalid system config: ")
        event("config refused")
        return
    event("config accepted")
    try:
        env = gym.make(env_id, config=config, compute_capacity_margin=False,
                       fidelity="ideal_thrust")
    except ValueError as err:  # the system's model may refuse a degenerate team, by name
        assert "singular" in str(err) or "alpha" in str(err) or "cable" in str(err), err
        return
    obs, _ = env.reset(seed=0)
    check_contract(env, obs)
    _, _, terminated, _, info = env.step(np.zeros(env.action_space.shape))
    assert not (terminated and info["termination"].startswith("crash:")), (config, info)
    env.close()


# ---------------------------------------------------------------------------- actions
ACTION_VALUES = st.one_of(st.floats(-1.0, 1.0), st.sampled_from([-1.0, 1.0, 0.0]),
                          st.floats(-1e30, 1e30), st.sampled_from([-3.4e38, 3.4e38]))


@pytest.fixture(scope="module")
def envs():
    made = {(env_id, fidelity): gym.make(env_id, compute_capacity_margin=False,
                                         fidelity=fidelity,
                                         scenario=f"{SYSTEM[env_id]}/hover")
            for env_id in ENV_IDS for fidelity in ("rigid_body", "ideal_thrust")}
    yield made
    for env in made.values():
        env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("fidelity", ["rigid_body", "ideal_thrust"])
@FAST
@given(data=st.data(), seed=st.integers(0, 2**31 - 1))
def test_action_sequences_keep_the_contract_and_reset_recovers(envs, env_id, fidelity, data,
                                                               seed) -> None:
    env = envs[(env_id, fidelity)]
    size = env.action_space.shape[0]
    actions = data.draw(st.lists(arrays(np.float64, size, elements=ACTION_VALUES),
                                 min_size=1, max_size=40))
    repeat = data.draw(st.integers(1, 10))
    obs, info = env.reset(seed=seed)
    check_contract(env, obs)
    assert info["termination"] is None
    ended = False
    for action in actions:
        for _ in range(repeat):
            ended = step_checked(env, action)
            if ended:
                break
        if ended:
            break
    obs, info = env.reset(seed=seed + 1)  # recovery after any end
    check_contract(env, obs)
    assert info["termination"] is None
    assert not step_checked(env, np.zeros(size))


@pytest.mark.parametrize("env_id", ENV_IDS)
@settings(max_examples=6, deadline=None, derandomize=True)
@given(data=st.data(), seed=st.integers(0, 2**20))
def test_batched_env_keeps_the_contract(env_id, data, seed) -> None:
    vec = gym.make_vec(env_id, num_envs=4, vectorization_mode="vector_entry_point")
    size = vec.single_action_space.shape[0]
    obs, _ = vec.reset(seed=seed)
    assert obs.shape == vec.observation_space.shape and obs.dtype == np.float32
    steps = data.draw(st.lists(arrays(np.float64, (4, size), elements=ACTION_VALUES),
                               min_size=1, max_size=30))
    for actions in steps:
        obs, reward, terminated, truncated, info = vec.step(actions)
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))
        assert terminated.dtype == bool and truncated.dtype == bool
        ended = terminated | truncated
        assert all((r is not None) == e for r, e in zip(info["termination"], ended,
                                                        strict=True))
    vec.close()
