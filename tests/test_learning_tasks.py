"""Tasks built for learning: trim at zero action, bounded reward, scaled bounded
observations, termination reasons, and residual policies that reduce to the baseline."""

import gymnasium as gym
import numpy as np
import pytest

import multilift  # noqa: F401
from multilift.envs.core.action_map import ACTION_LEVELS
from multilift.envs.wrappers.residual import ResidualWrapper
from multilift.evaluation.episodes import fly_episode, run_episode
from multilift.evaluation.policies import ControllerPolicy
from multilift.evaluation.residual import baseline_for, residual_env, residual_vector_env

pytestmark = pytest.mark.integration
SYSTEMS = ("multilift/ACTS-v1", "multilift/FlyCrane-v1")


@pytest.mark.parametrize("env_id", SYSTEMS)
@pytest.mark.parametrize("level", ACTION_LEVELS)
def test_zero_action_survives_a_full_hover_episode(env_id, level):
    env = gym.make(env_id, action_level=level, fidelity="rigid_body")
    obs, _ = env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    rewards = []
    while True:
        obs, reward, terminated, truncated, info = env.step(zero)
        assert env.observation_space.contains(obs)
        rewards.append(reward)
        if terminated or truncated:
            break
    assert not terminated and info["termination"] == "time_limit"
    assert info["time"] == pytest.approx(env.unwrapped.scenario.task.duration_s)
    # The trim holds the team: the load stays within its initial perturbation (+-2 cm
    # per axis) plus what the open-loop rotor level drifts (no attitude feedback there).
    bound = 0.4 if level == "rotor" else 0.05
    assert info["position_error_m"] < bound
    assert 0.0 < min(rewards) and max(rewards) <= 1.0


@pytest.mark.parametrize("env_id", SYSTEMS)
def test_zero_thrust_vector_action_is_the_static_thrust(env_id):
    env = gym.make(env_id, action_level="thrust_vector")
    u = env.unwrapped
    home = u._positions_from_coordinates(u.home, u.config)
    static = u._static_thrusts(*home)
    np.testing.assert_allclose(u.action_map.to_physical(np.zeros(u.action_map.size)), static)
    q = u.config.quadrotor
    hi = u.action_map.to_physical(np.ones(u.action_map.size))
    lo = u.action_map.to_physical(-np.ones(u.action_map.size))
    np.testing.assert_allclose(hi[:, 2], q.max_thrust)  # the whole range, inside the limits
    np.testing.assert_allclose(lo[:, 2], q.min_thrust)
    # Weights sum to 1: hovering at the reference with no effort earns just under 1.
    assert sum(u.reward_weights.values()) == pytest.approx(1.0)


def test_crash_earns_nothing_and_says_why():
    env = gym.make("multilift/ACTS-v1", action_level="thrust_vector")
    env.reset(seed=0)
    falling = -np.ones(9, dtype=np.float32)
    falling[0::3] = falling[1::3] = 0.0  # no thrust at all: the team falls
    for _ in range(1000):
        _, reward, terminated, truncated, info = env.step(falling)
        if terminated:
            break
    assert terminated and reward == 0.0
    assert info["termination"].startswith("crash:") or info["termination"] == "tracking_error"
    with pytest.warns(UserWarning, match="after the episode ended"):
        env.step(falling)


def test_termination_threshold_comes_from_the_task():
    scenario = {"base": "hover", "task": {"kind": "hover", "max_position_error_m": 0.001}}
    env = gym.make("multilift/ACTS-v1", scenario=scenario, action_level="velocity")
    env.reset(seed=0)  # starts up to 2 cm off: beyond 1 mm at once
    _, _, terminated, _, info = env.step(np.zeros(9, dtype=np.float32))
    assert terminated and info["termination"] == "tracking_error"


def test_observation_is_scaled_bounded_and_has_the_integral_when_asked():
    plain = gym.make("multilift/ACTS-v1", action_level="velocity")
    integ = gym.make("multilift/ACTS-v1", action_level="velocity", integral_time_constant_s=1.0)
    assert integ.observation_space.shape[0] == plain.observation_space.shape[0] + 3
    high = plain.observation_space.high
    assert np.isfinite(high[:3]).all() and np.isfinite(high[-9:]).all()  # errors, axes
    obs, _ = integ.reset(seed=1)
    np.testing.assert_array_equal(obs[-3:], 0.0)
    for _ in range(50):
        obs, *_ = integ.step(np.zeros(9, dtype=np.float32))
    err = obs[:3]  # scaled position error; the low-pass follows it
    assert np.all(np.sign(obs[-3:]) == np.sign(err)) and np.all(np.abs(obs[-3:]) > 0)


@pytest.mark.parametrize("kwargs, field", [
    ({"reward_weights": {"position": -1.0}}, "reward_weights"),
    ({"reward_weights": {"posiiton": 1.0}}, "posiiton"),
    ({"reward_widths": {"position_m": 0.0}}, "reward_widths"),
    ({"action_scale": 0.0}, "action_scale"),
    ({"action_scale": "big"}, "action_scale"),
    ({"integral_time_constant_s": -1.0}, "integral_time_constant_s"),
    ({"compute_capacity_margin": "no"}, "compute_capacity_margin"),
])
def test_bad_learning_options_name_the_field(kwargs, field):
    with pytest.raises((ValueError, TypeError), match=field):
        gym.make("multilift/ACTS-v1", **kwargs)


def test_action_scale_shrinks_the_range_around_the_trim():
    full = gym.make("multilift/ACTS-v1", action_level="velocity").unwrapped.action_map
    small = gym.make("multilift/ACTS-v1", action_level="velocity",
                     action_scale=0.1).unwrapped.action_map
    a = np.full(9, 0.5)
    np.testing.assert_allclose(small.to_physical(a), 0.1 * full.to_physical(a))


@pytest.mark.parametrize("env_id, controller, scenario", [
    ("multilift/ACTS-v1", "backstepping", "acts/trig-50hz-noise"),
    ("multilift/FlyCrane-v1", "robust-kinematic", "flycrane/nominal"),
])
def test_residual_at_scale_zero_is_the_baseline_bit_for_bit(env_id, controller, scenario):
    system = env_id.split("/")[1].split("-")[0].lower()
    base = run_episode(system, controller, scenario, seed=2,
                       env_kwargs={"compute_capacity_margin": False, "compute_hinf": False}
                       if system == "flycrane" else {"compute_capacity_margin": False})
    level = "velocity" if system == "flycrane" else "thrust_vector"
    env = residual_env(gym.make(env_id, scenario=scenario, action_level=level), controller,
                       scale=0.0)
    rng = np.random.default_rng(0)

    class Noise:
        def predict(self, obs, deterministic=True):
            return rng.uniform(-1, 1, env.action_space.shape).astype(np.float32), None

    rec = fly_episode(env, Noise(), seed=2)
    np.testing.assert_array_equal(np.asarray(rec.position_error),
                                  np.asarray(base.recorder.position_error))
    np.testing.assert_array_equal(np.asarray(rec.actual), np.asarray(base.recorder.actual))


def test_batched_residual_equals_single_residuals():
    kwargs = {"scenario": "flycrane/random-disturbance", "action_level": "velocity",
              "integral_time_constant_s": 2.0}
    residual = {"controller": "robust-kinematic", "scale": 0.2, "policy_repeat": 3}
    venv = residual_vector_env(gym.make_vec(
        "multilift/FlyCrane-v1", num_envs=3, vectorization_mode="vector_entry_point",
        autoreset_mode=gym.vector.AutoresetMode.SAME_STEP, **kwargs).unwrapped, **residual)
    singles = [residual_env(gym.make("multilift/FlyCrane-v1", **kwargs), **residual)
               for _ in range(3)]
    obs_b, _ = venv.reset(seed=10)
    obs_s = np.stack([env.reset(seed=10 + i)[0] for i, env in enumerate(singles)])
    np.testing.assert_array_equal(obs_b, obs_s)
    rng = np.random.default_rng(1)
    for _ in range(5):
        actions = rng.uniform(-1, 1, (3, 9)).astype(np.float32)
        obs_b, rew_b, *_ = venv.step(actions)
        out = [env.step(a) for env, a in zip(singles, actions, strict=True)]
        np.testing.assert_array_equal(obs_b, np.stack([o[0] for o in out]))
        np.testing.assert_array_equal(rew_b, np.array([o[1] for o in out]))


def test_random_disturbance_is_drawn_per_episode_from_the_seed():
    env = gym.make("multilift/FlyCrane-v1", scenario="flycrane/random-disturbance")
    draws = []
    for seed in (0, 1, 0):
        env.reset(seed=seed)
        d = env.unwrapped.episode_disturbance
        assert 0.0 <= d["start_time_s"] <= 40.0
        assert np.all(np.abs(d["low_level_force_n"]) <= 1.7)
        draws.append(d["low_level_force_n"])
    np.testing.assert_array_equal(draws[0], draws[2])
    assert not np.array_equal(draws[0], draws[1])


def test_controller_policy_and_residual_share_the_baseline_action():
    env = gym.make("multilift/ACTS-v1")
    wrapped = residual_env(env, "backstepping", scale=0.0)
    wrapped.reset(seed=0)
    policy = ControllerPolicy(wrapped.controller, env)
    a, _ = policy.predict(None)
    assert a.dtype == np.float32 and a.shape == env.action_space.shape


def test_the_residual_wrapper_takes_a_controller_object_at_the_env_level():
    env = gym.make("multilift/ACTS-v1")
    with pytest.raises(TypeError, match="controller must be a controller object"):
        ResidualWrapper(env, "backstepping")
    velocity = gym.make("multilift/ACTS-v1", action_level="velocity")
    with pytest.raises(ValueError, match="action_level"):
        ResidualWrapper(velocity, baseline_for("backstepping", env))
    ours = ResidualWrapper(env, baseline_for("backstepping", env), scale=0.0)
    named = residual_env(gym.make("multilift/ACTS-v1"), "backstepping", scale=0.0)
    ours.reset(seed=3)
    named.reset(seed=3)
    action = np.ones(env.action_space.shape, dtype=np.float32)
    for _ in range(3):
        np.testing.assert_array_equal(ours.step(action)[0], named.step(action)[0])


RANDOM_MASSES = {"base": "hover", "randomization": {
    "payload_mass_scale": [0.7, 1.3], "quad_mass_scale": [0.9, 1.1], "thrust_scale": [0.95, 1.05]}}


def test_randomized_masses_are_drawn_per_episode_and_per_copy_in_the_batch():
    venv = gym.make_vec("multilift/ACTS-v1", num_envs=3, vectorization_mode="vector_entry_point",
                        scenario=RANDOM_MASSES, action_level="velocity")
    singles = [gym.make("multilift/ACTS-v1", scenario=RANDOM_MASSES, action_level="velocity")
               for _ in range(3)]
    venv.reset(seed=20)
    for i, env in enumerate(singles):
        env.reset(seed=20 + i)
    copies = venv.unwrapped.envs
    load = copies[0].sim.model.body("load").id
    masses = [c.sim.model.body_mass[load] for c in copies]
    assert len(set(masses)) == 3  # each copy its own draw, within the range
    built = copies[0].config.load.mass
    assert all(0.7 * built <= m <= 1.3 * built for m in masses)
    actions = np.zeros((3, 9), dtype=np.float32)
    for _ in range(30):  # the batch steps each copy with its own model
        venv.step(actions)
        for env in singles:
            env.step(actions[0])
    for c, env in zip(copies, singles, strict=True):
        np.testing.assert_array_equal(c.physical_state()["load_pos"],
                                      env.unwrapped.physical_state()["load_pos"])
    # Only the load randomised, the nominal trim thrusts held: heavier loads sink faster.
    payload = {"base": "hover", "randomization": {"payload_mass_scale": [0.7, 1.3]},
               "task": {"kind": "hover", "initial_noise": [0.0] * 9}}
    venv = gym.make_vec("multilift/ACTS-v1", num_envs=3, vectorization_mode="vector_entry_point",
                        scenario=payload, action_level="thrust_vector")
    venv.reset(seed=0)
    for _ in range(20):
        venv.step(actions)
    copies = venv.unwrapped.envs
    masses = [c.sim.model.body_mass[load] for c in copies]
    z = [c.physical_state()["load_pos"][2] for c in copies]
    assert list(np.argsort(z)) == list(np.argsort(masses)[::-1])


def test_randomized_cable_lengths_and_noise_start_taut_and_differ_per_copy():
    scenario = {"base": "hover", "measurement": {"position_noise_m": 0.002},
                "randomization": {"cable_length_scale": [0.9, 1.1], "noise_scale": [0.5, 1.5]}}
    venv = gym.make_vec("multilift/FlyCrane-v1", num_envs=3,
                        vectorization_mode="vector_entry_point", scenario=scenario)
    venv.reset(seed=3)
    kern = venv.unwrapped._kernel
    lengths, amplitudes = [], []
    for e, copy in enumerate(venv.unwrapped.envs):
        m = copy.sim.model
        built = np.array([c.length for c in copy.config.cables])
        scale = m.tendon_range[:, 1] / built
        assert np.allclose(scale, scale[0]) and 0.9 <= scale[0] <= 1.1
        lengths.append(scale[0])
        amplitudes.append(kern.noise_amplitude[e, 0] / 0.002)
        # The episode starts with every cable at its drawn length, stretched by the soft
        # limit's rest stretch under its static tension (micrometres): taut and loaded.
        stretch = copy.data.ten_length - m.tendon_range[:, 1]
        assert np.all(stretch >= 0.0) and np.all(stretch < 1e-5), stretch
    assert len(set(lengths)) == 3 and all(0.5 <= a <= 1.5 for a in amplitudes)
    for _ in range(100):
        _, _, terminated, _, info = venv.step(np.zeros((3, 9), dtype=np.float32))
        assert not terminated.any()
    assert np.all(info["position_error_m"] < 0.05)


def test_motor_lag_randomization_needs_lagged_rotors():
    with pytest.raises(ValueError, match="motor_time_constant"):
        gym.make("multilift/ACTS-v1", scenario={
            "base": "hover", "randomization": {"motor_time_constant_scale": [0.5, 2.0]}})
