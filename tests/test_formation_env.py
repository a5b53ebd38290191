"""multilift/BearingFormation-v0: API, sensing, the yaw-rate level, refusals, PettingZoo."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test

import multilift  # noqa: F401 - registers the ids
from multilift.envs import parallel_env
from multilift.envs.models import bearing as bm
from multilift.envs.models.rotations import wrap_angle
from multilift.envs.systems.formation import BearingFormationEnv

pytestmark = pytest.mark.integration


@pytest.mark.parametrize("scenario", ["formation/converge-n4", "formation/fov"])
def test_gymnasium_checker(scenario):
    env = gym.make("multilift/BearingFormation-v0", scenario=scenario)
    check_env(env.unwrapped, skip_render_check=True)


def test_reward_is_the_sum_of_its_terms_and_a_zero_action_hovers():
    env = BearingFormationEnv(scenario="formation/converge-n6")
    env.reset(seed=3)
    start = env.physical_state()["quad_pos"]
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
        terms = sum(v for k, v in info.items() if k.startswith("reward_"))
        assert reward == pytest.approx(terms) and 0.0 < reward <= 1.0
        assert not terminated and not truncated and env.observation_space.contains(obs)
    assert np.abs(env.physical_state()["quad_pos"] - start).max() < 0.02


def test_same_seed_same_episode_and_seeds_differ():
    def episode(seed):
        env = BearingFormationEnv(scenario="formation/converge-n4")
        obs = [env.reset(seed=seed)[0]]
        rng = np.random.default_rng(0)
        for _ in range(10):
            obs.append(env.step(rng.uniform(-1, 1, env.action_space.shape))[0])
        return np.array(obs)

    np.testing.assert_array_equal(episode(5), episode(5))
    assert np.abs(episode(5)[0] - episode(6)[0]).max() > 0.1


def test_bearings_are_in_the_observers_frame_and_the_camera_hides_what_is_outside():
    env = BearingFormationEnv(scenario="formation/fov", config={
        "sensing": {"bearing_noise_deg": 0.0, "range_noise_m": 0.0}})
    env.reset(seed=0)
    st = env.physical_state()
    np.testing.assert_allclose(st["bearings"], bm.bearings(st["quad_pos"], st["yaw"],
                                                            env.formation.edges), atol=1e-12)
    assert env.measurement()["visible"].all()  # starts see every neighbour
    # Turn agent 0 away (yaw + pi): it sees nothing, the others still see it.
    action = np.zeros(env.action_space.shape)
    action[3] = 1.0  # yaw-rate command of agent 0, +90 deg/s
    for _ in range(40):
        env.step(action)
    meas = env.measurement()
    mine = env.formation.edges[:, 0] == 0
    assert not meas["visible"][mine].any()
    np.testing.assert_array_equal(meas["bearings"][mine], 0.0)
    np.testing.assert_array_equal(meas["ranges"][mine], 0.0)
    truth = env.physical_state()["bearings"]
    np.testing.assert_array_equal(meas["visible"],
                                  bm.in_field_of_view(truth, env.formation.fov_half_angle))
    obs = env.agent_observation(env.step(action)[0], 0)
    assert np.all(obs[13 + 6::8] == 0.0)  # agent 0's "seen" flags


def test_velocity_and_yaw_rate_commands_are_tracked_onboard():
    env = BearingFormationEnv(scenario="formation/converge-n4", config={
        "task": {"start": "perturbed", "start_spread_m": 0.0, "start_yaw_spread_deg": 0.0}})
    env.reset(seed=0)
    yaw0 = env.physical_state()["yaw"].copy()
    command = np.tile([0.5, -0.25, 0.1, np.deg2rad(30.0)], (env.n, 1))
    action = env.action_map.to_normalized(command)
    for _ in range(40):  # 2 s
        env.step(action)
    st = env.physical_state()
    np.testing.assert_allclose(st["quad_vel"], np.tile(command[0, :3], (env.n, 1)), atol=0.02)
    np.testing.assert_allclose(wrap_angle(st["yaw"] - yaw0), np.deg2rad(60.0),
                               atol=np.deg2rad(4.0))


def test_ten_agents_from_config():
    env = BearingFormationEnv(config={"n_agents": 10, "desired": {"size_m": 5.0},
                                      "task": {"start_spread_m": 5.0}})
    obs, _ = env.reset(seed=0)
    assert env.action_space.shape == (40,) and obs.shape == (10 * env.agent_width,)
    assert env.formation.m == 30
    env.step(np.zeros(40))


@pytest.mark.parametrize("n", range(3, 17))
def test_every_team_size_builds_from_the_defaults_alone(n):
    env = BearingFormationEnv(n_agents=n)
    model = env.formation
    assert model.n == n and model.max_out_degree == min(3, n - 1)
    assert bm.is_bearing_rigid(model.desired_positions, model.desired_yaws, model.edges)
    env.reset(seed=n)
    start = env.physical_state()["quad_pos"]
    gaps = np.linalg.norm(start[:, None] - start[None], axis=-1) + np.eye(n) * 1e9
    assert gaps.min() >= env.config.task.start_min_separation_m
    _, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
    assert not terminated and not truncated and info["termination"] is None


def test_explicit_sizes_are_kept_and_defaults_scale_with_the_team():
    small, big = BearingFormationEnv(n_agents=4).config, BearingFormationEnv(n_agents=16).config
    assert small.desired_size_m() == small.start_spread_m() == 3.0
    assert big.desired_size_m() == big.start_spread_m() == pytest.approx(6.0)
    kept = BearingFormationEnv(scenario="formation/converge-n8", n_agents=10).config
    assert kept.desired_size_m() == kept.start_spread_m() == 4.0


def test_a_non_rigid_graph_is_refused_before_the_run_saying_why():
    path = [[0, 1], [1, 0], [1, 2], [2, 3]]  # agent 3 measures nobody
    with pytest.raises(ValueError, match=r"not infinitesimally bearing rigid: rank B = \d+ "
                       r".*kernel dimension \d+ > 5.*agent\(s\) \[\d\] measure no bearing"):
        BearingFormationEnv(config={"graph": {"kind": "edges", "edges": path}})
    with pytest.raises(ValueError, match="run is refused"):
        gym.make("multilift/BearingFormation-v0", config={"graph": {"kind": "edges",
                                                                    "edges": path}})


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"action_level": "thrust_vector"}, "action_level"),
    ({"fidelity": "ideal_thrust"}, "fidelity"),
    ({"n_agents": 2}, "n_agents"),
    ({"scenario": "formation/converge"}, "known for formation"),
    ({"config": {"sensing": {"fov_half_angel_deg": 60}}}, "fov_half_angel_deg"),
    ({"config": {"sensing": {"fov_half_angle_deg": 10}}}, "outside the camera"),
    ({"config": {"graph": {"kind": "cyclic", "neighbours": 4}}}, "neighbours"),
    ({"control_rate_hz": 7.0}, "control_rate_hz"),
])
def test_bad_arguments_are_refused_by_name(kwargs, match):
    with pytest.raises(ValueError, match=match):
        BearingFormationEnv(**kwargs)


def test_pettingzoo_api_and_seed_tests():
    env = parallel_env("BearingFormation", scenario="formation/converge-n4")
    parallel_api_test(env, num_cycles=30)
    parallel_seed_test(lambda: parallel_env("BearingFormation",
                                            scenario="formation/converge-n4"), num_cycles=10)


def test_each_agent_observes_only_its_own_state_and_bearings():
    env = parallel_env("BearingFormation", scenario="formation/converge-n6")
    obs, _ = env.reset(seed=2)
    single = env.env
    team = single._observe()
    for i, agent in enumerate(env.possible_agents):
        np.testing.assert_array_equal(obs[agent], single.agent_observation(team, i))
        assert env.observation_space(agent) is env.observation_space(agent)
        assert obs[agent].shape == (single.agent_width,)
    # Agent 5's block holds its own velocity, not agent 1's.
    actions = {a: np.zeros(4, np.float32) for a in env.possible_agents}
    actions["quad_5"] = np.array([1, 0, 0, 0], np.float32)
    for _ in range(5):
        obs, *_ = env.step(actions)
    assert obs["quad_5"][0] > 0.1 and abs(obs["quad_1"][0]) < 0.05
    with pytest.raises(ValueError, match="communication"):
        parallel_env("BearingFormation", communication={"neighbours": True})
