"""Agents that fail alone, the agent-id option and the agents' own reward terms.

A 4-quadrotor cable team (``multilift/CableTeam-v1``) loses quadrotor 0 to a motor fault
(``cableteam/fault-quad-lost``, the fault moved earlier): its agent leaves while the
other three fly on, in the PettingZoo env and in the batch.
"""

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from multilift.envs import parallel_env, parallel_vec_env
from multilift.envs.core.termination import TERMINATION_CODES

pytestmark = pytest.mark.integration

LOST = TERMINATION_CODES["agent:motor_lost"]


def lost_at(start_s):
    """The shipped scenario with quadrotor 0 lost at ``start_s``."""
    return {"base": "fault-quad-lost", "faults": [
        {"kind": "motor", "quadrotor": 0, "start_time_s": start_s, "thrust_scale": 0.0}]}


def team(start_s=0.3, **kwargs):
    return parallel_env("CableTeam", n_quadrotors=4, scenario=lost_at(start_s),
                        action_level="velocity", **kwargs)


def climb_to_reference(env, obs):
    """Each live agent commands a velocity toward the load's reference (a P on its error)."""
    return {a: np.clip(obs[a][:3] / 10.0, -1.0, 1.0) for a in env.agents}


def test_a_lost_quadrotor_leaves_and_the_team_goes_on():
    env = team()
    obs, _ = env.reset(seed=0)
    died_at = None
    for step in range(150):
        before = list(env.agents)
        obs, rewards, term, trunc, infos = env.step(climb_to_reference(env, obs))
        assert set(obs) == set(rewards) == set(term) == set(infos) == set(before)
        if term.get("quad_0") and died_at is None:
            died_at = step
            assert infos["quad_0"]["agent_termination_code"] == LOST
            assert rewards["quad_0"] == 0.0
            assert infos["quad_0"]["termination_code"] == 0  # the team goes on
            assert env.agents == ["quad_1", "quad_2", "quad_3"]
            assert not any(term[a] or trunc[a] for a in env.agents)
            assert all(rewards[a] > 0 for a in env.agents)
        if not env.agents:
            break
    assert died_at is not None
    assert step - died_at >= 20, "the team went on fewer than 20 periods after the loss"


def test_a_dead_agent_s_action_is_ignored():
    env = team(start_s=0.0)
    env.reset(seed=0)
    env.step({a: np.zeros(3) for a in env.agents})
    assert "quad_0" not in env.agents
    joint = env.joint_action({a: np.ones(3) for a in env.possible_agents})
    assert np.all(joint[:3] == 0.0) and np.all(joint[3:] == 1.0)
    with pytest.raises(ValueError, match="missing"):
        env.joint_action({"quad_0": np.zeros(3)})


def test_parallel_api_with_an_agent_leaving():
    parallel_api_test(team(start_s=0.0), num_cycles=50)


def test_a_weakened_motor_does_not_end_its_agent():
    scenario = {"base": "fault-quad-lost", "faults": [
        {"kind": "motor", "quadrotor": 0, "start_time_s": 0.0, "thrust_scale": 0.7}]}
    env = parallel_env("CableTeam", n_quadrotors=4, scenario=scenario)
    env.reset(seed=0)
    _, _, term, _, _ = env.step({a: np.zeros(3) for a in env.agents})
    assert not any(term.values()) and len(env.agents) == 4


@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
def test_the_batch_masks_a_dead_agent(mode):
    venv = parallel_vec_env("CableTeam", 2, n_quadrotors=4, scenario=lost_at(0.0),
                            action_level="velocity", autoreset_mode=mode, reward_mix=0.5)
    venv.reset(seed=0)
    actions = np.ones((2, 4, 3))  # the dead agent's are ignored
    for _ in range(3):
        _, rewards, term, trunc, info = venv.step(actions)
        assert info["alive"].tolist() == [[False, True, True, True]] * 2
        assert term[:, 0].all() and not term[:, 1:].any() and not trunc.any()
        assert np.all(rewards[:, 0] == 0.0) and np.all(rewards[:, 1:] > 0.0)
        assert np.all(info["agent_termination_code"][:, 0] == LOST)
        assert np.all(info["agent_termination_code"][:, 1:] == 0)


def test_the_batch_agrees_with_the_parallel_env():
    env = team(start_s=0.0, reward_mix=0.3)
    venv = parallel_vec_env("CableTeam", 1, n_quadrotors=4, scenario=lost_at(0.0),
                            action_level="velocity", reward_mix=0.3)
    obs, _ = env.reset(seed=3)
    local, _ = venv.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(5):
        act = rng.uniform(-0.3, 0.3, (1, 4, 3))
        obs, rewards, term, _, _ = env.step({a: act[0, i] for i, a in
                                             enumerate(env.possible_agents) if a in env.agents})
        local, vrewards, vterm, _, _ = venv.step(act)
        for i, a in enumerate(env.possible_agents):
            if a in obs:
                np.testing.assert_array_equal(obs[a], local[0, i])
                assert rewards[a] == vrewards[0, i] and term[a] == vterm[0, i]


def test_agent_id_appends_a_one_hot():
    plain = parallel_env("ACTS")
    env = parallel_env("ACTS", agent_id=True)
    d = plain.observation_space("quad_0").shape[0]
    assert env.observation_space("quad_0").shape == (d + 3,)
    obs, _ = env.reset(seed=0)
    for i, a in enumerate(env.possible_agents):
        assert obs[a][d:].tolist() == np.eye(3)[i].tolist()
        assert env.observation_space(a).contains(obs[a])
    venv = parallel_vec_env("ACTS", 2, agent_id=True)
    local, _ = venv.reset(seed=0)
    assert venv.obs_dim == d + 3 and local.shape == (2, 3, d + 3)
    np.testing.assert_array_equal(local[:, :, d:], np.broadcast_to(np.eye(3), (2, 3, 3)))


def test_the_own_coordinate_reward_term():
    env = parallel_env("ACTS", reward_mix=1.0,
                       agent_reward_weights={"effort": 0.0, "coordinate": 1.0})
    env.reset(seed=0)
    _, rewards, _, _, _ = env.step({a: np.zeros(3) for a in env.agents})
    angles = env.state()[env.env.observation_layout().indices("cable_angle_error")]
    width = env.env.reward_widths["angle_rad"]
    for i, a in enumerate(env.possible_agents):
        own = angles[2 * i:2 * i + 2].astype(float)
        assert rewards[a] == pytest.approx(np.exp(-own @ own / width ** 2))


def test_the_clearance_reward_term_is_each_agents_own_gap():
    env = parallel_env("CableTeam", n_quadrotors=4, reward_mix=1.0,
                       agent_reward_weights={"effort": 0.0, "clearance": 1.0})
    env.reset(seed=0)
    _, rewards, _, _, _ = env.step({a: np.zeros(3) for a in env.agents})
    inner = env.env.unwrapped
    quads = inner.physical_state()["quad_pos"]
    radius = inner.config.quadrotor.radius
    for i, a in enumerate(env.possible_agents):
        gap = min(np.linalg.norm(quads[i] - quads[j]) for j in range(4) if j != i)
        expected = np.clip((gap - 2 * radius) / (2 * radius), 0.0, 1.0)
        assert rewards[a] == pytest.approx(expected, abs=1e-3)  # float32 observation
    assert 0.0 < min(rewards.values())


def test_the_clearance_term_falls_as_two_quadrotors_close_in():
    from multilift.envs.multiagent.rewards import agent_rewards

    clearance = np.array([[1.0, 0.25, 0.25]])
    rewards = agent_rewards(np.ones(1), np.zeros((1, 3, 3)), np.zeros(1, bool), 1.0, 1.0,
                            np.ones((1, 3), bool), {"effort": 0.0, "coordinate": 0.0,
                                                    "clearance": 1.0}, clearance=clearance)
    np.testing.assert_allclose(rewards, clearance)
    with pytest.raises(ValueError, match="clearance"):
        agent_rewards(np.ones(1), np.zeros((1, 3, 3)), np.zeros(1, bool), 1.0, 1.0,
                      np.ones((1, 3), bool), {"effort": 0.0, "coordinate": 0.0,
                                              "clearance": 1.0})


def test_the_clearance_term_needs_a_load_system():
    with pytest.raises(ValueError, match="clearance"):
        parallel_env("BearingFormation", reward_mix=0.5,
                     agent_reward_weights={"effort": 0.5, "clearance": 0.5})


@pytest.mark.parametrize("bad", [{"effort": 0.5}, {"effort": -1.0, "coordinate": 2.0},
                                 {"collisions": 1.0}, {"effort": "1"}])
def test_bad_agent_reward_weights_are_named(bad):
    with pytest.raises(ValueError, match="agent_reward_weights"):
        parallel_env("ACTS", agent_reward_weights=bad)
