"""What learning on the bearing formation needs: the coarse bearing term, each agent's own
bearing reward, and the learning curve's formation row."""

import numpy as np
import pytest

import multilift  # noqa: F401 - registers the ids
from multilift.envs import parallel_vec_env
from multilift.envs.systems.formation import BearingFormationEnv
from multilift.training.learning_curve import FORMATION_EVAL_COLUMNS, describe, evaluate

pytestmark = pytest.mark.integration


def test_coarse_bearing_term_is_a_laplace_kernel_with_its_own_width_and_off_by_default():
    weights = {"bearing": 0.3, "bearing_coarse": 0.4}
    widths = {"bearing": 0.1, "bearing_coarse": 1.0}
    default = BearingFormationEnv(scenario="formation/converge-n4")
    coarse = BearingFormationEnv(scenario="formation/converge-n4", reward_weights=weights,
                                 reward_widths=widths)
    action = np.zeros(default.action_space.shape)
    for env in (default, coarse):
        env.reset(seed=4)
    for _ in range(5):
        _, _, _, _, info = default.step(action)
        _, reward, _, _, info_c = coarse.step(action)
        assert info["reward_bearing_coarse"] == 0.0
        err = info_c["bearing_error"]
        assert err == pytest.approx(info["bearing_error"])
        assert info_c["reward_bearing_coarse"] == pytest.approx(0.4 * np.exp(-err))
        assert info_c["reward_bearing"] == pytest.approx(0.3 * np.exp(-(err / 0.1) ** 2))
        assert reward == pytest.approx(sum(v for k, v in info_c.items()
                                           if k.startswith("reward_")))


def test_own_bearing_columns_hold_each_agents_measured_and_desired_bearings():
    env = BearingFormationEnv(scenario="formation/converge-n6")
    obs, _ = env.reset(seed=1)
    measured, desired = env.own_bearing_columns()
    assert measured.shape == desired.shape == (env.n, 3 * env._slots.shape[1])
    for i in range(env.n):
        block = env.agent_observation(obs, i)
        for s, k in enumerate(env._slots[i]):
            cols = slice(3 * s, 3 * s + 3)
            if k < 0:
                assert not obs[measured[i, cols]].any() and not obs[desired[i, cols]].any()
                continue
            np.testing.assert_array_equal(obs[measured[i, cols]], block[13 + 8 * s:16 + 8 * s])
            np.testing.assert_array_equal(obs[desired[i, cols]], block[16 + 8 * s:19 + 8 * s])
            # Desired bearings are unit vectors; a seen measured one too.
            assert np.linalg.norm(obs[desired[i, cols]]) == pytest.approx(1.0, abs=1e-5)


def test_agents_own_bearing_reward_rewards_the_agent_whose_bearings_are_right():
    kwargs = {"scenario": "formation/converge-n4", "reward_mix": 1.0,
              "agent_reward_weights": {"effort": 0.0, "coordinate": 1.0}}
    venv = parallel_vec_env("BearingFormation", 2, **kwargs)
    venv.reset(seed=5)
    _, rewards, *_ = venv.step(np.zeros((2, venv.n_agents, 4)))
    env = venv.envs[0]
    measured, desired = env.own_bearing_columns()
    team_obs = venv.state()[0].astype(float)
    err2 = ((team_obs[measured] - team_obs[desired]) ** 2).sum(axis=1)
    np.testing.assert_allclose(rewards[0], np.exp(-err2), rtol=1e-6)  # w_C: 1 by default
    assert np.ptp(rewards[0]) > 0.01  # the agents differ: each earns its own


def test_learning_curve_row_of_a_formation_names_its_own_metrics():
    class Hover:
        def reset(self):
            pass

        def predict(self, obs, deterministic=True):
            return np.zeros(16, np.float32), None

    def make_env():
        return BearingFormationEnv(scenario={"base": "converge-n4", "task": {"duration_s": 2.0}})

    row = evaluate(make_env, Hover(), [0, 1], steps=10, wall_s=1.0)
    assert tuple(row) == FORMATION_EVAL_COLUMNS
    assert row["crash_fraction"] == 0.0 and row["success_fraction"] == 0.0
    assert row["final_bearing_error"] > 0.05 and np.isnan(row["convergence_time_s"])
    assert "final bearing error" in describe(row, 2)


def test_agents_that_do_not_observe_their_position_see_the_same_bearings():
    seen = BearingFormationEnv(scenario="formation/converge-n4")
    blind = BearingFormationEnv(scenario="formation/converge-n4", observe_position=False)
    a, _ = seen.reset(seed=2)
    b, _ = blind.reset(seed=2)
    for _ in range(3):
        a, *_ = seen.step(np.full(seen.action_space.shape, 0.3))
        b, *_ = blind.step(np.full(blind.action_space.shape, 0.3))
    a, b = a.reshape(seen.n, -1), b.reshape(blind.n, -1)
    assert not b[:, 5:8].any() and np.abs(a[:, 5:8]).max() > 0.0
    np.testing.assert_array_equal(np.delete(a, [5, 6, 7], axis=1),
                                  np.delete(b, [5, 6, 7], axis=1))
    with pytest.raises(TypeError, match="observe_position"):
        BearingFormationEnv(observe_position="no")
