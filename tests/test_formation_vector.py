"""The batched bearing formation equals N single envs bit for bit, both autoreset modes."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import multilift  # noqa: F401 - registers the ids
from multilift.envs import parallel_env, parallel_vec_env
from multilift.envs.systems.formation import BearingFormationEnv
from multilift.envs.systems.formation_vector import FormationVectorEnv

pytestmark = pytest.mark.integration

ID = "multilift/BearingFormation-v0"
# 1 s episodes (20 steps), sensing noise on: several autoresets in a 50-step rollout.
KWARGS = {"scenario": {"base": "formation/converge-n4", "task": {"duration_s": 1.0}}}
# Camera cones, an obstacle, a manoeuvre from 0.3 s (translation, turn, growth), noise.
OBSTACLE = {"scenario": {"base": "formation/obstacle", "task": {
    "duration_s": 1.0, "manoeuvre": {"start_time_s": 0.3, "velocity": [0.4, 0.0, 0.1],
                                     "yaw_rate_deg_s": 10.0, "scale_rate": 0.01}}}}
MODES = [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP]


def assert_info_row(info, e, single):
    assert set(info) - {"final_obs", "_final_obs"} == set(single)
    for key, value in single.items():
        if key == "termination":
            assert info[key][e] == value
        else:
            np.testing.assert_array_equal(info[key][e], value, err_msg=key)


def assert_same_copy(batched, single):
    """The copy's state and measurement read from the batch equal the single env's."""
    for get in (lambda env: env.physical_state(), lambda env: env.measurement()):
        b, s = get(batched), get(single)
        assert b.keys() == s.keys()
        for key in s:
            np.testing.assert_array_equal(b[key], s[key], err_msg=key)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("kwargs", [KWARGS, OBSTACLE], ids=["converge-n4", "obstacle"])
def test_vector_entry_point_equals_single_envs(mode, kwargs):
    num = 3
    venv = gym.make_vec(ID, num_envs=num, vectorization_mode="vector_entry_point",
                        autoreset_mode=mode, **kwargs)
    assert isinstance(venv, FormationVectorEnv)
    singles = [BearingFormationEnv(**kwargs) for _ in range(num)]
    obs, info = venv.reset(seed=11)
    for e, env in enumerate(singles):
        o, i = env.reset(seed=11 + e)
        np.testing.assert_array_equal(obs[e], o)
        assert_info_row(info, e, i)
    rng = np.random.default_rng(4)
    pending = [False] * num
    ends = 0
    for _ in range(50):
        actions = rng.uniform(-1.2, 1.2, venv.action_space.shape)  # some clipped
        obs, rew, term, trunc, info = venv.step(actions)
        assert info["termination_code"].dtype == np.int64
        assert obs.dtype == np.float32 and rew.dtype == np.float64
        for e, env in enumerate(singles):
            if pending[e]:  # NEXT_STEP: this step reset the copy
                o, i = env.reset()
                pending[e] = False
                np.testing.assert_array_equal(obs[e], o)
                assert not term[e] and not trunc[e] and rew[e] == 0.0
                assert_info_row(info, e, {**i, "termination": None, "termination_code": 0})
                continue
            o, r, te, tr, i = env.step(actions[e])
            assert (rew[e], term[e], trunc[e]) == (r, te, tr)
            assert_info_row(info, e, i)
            if te or tr:
                ends += 1
                if mode == AutoresetMode.SAME_STEP:
                    assert info["_final_obs"][e]
                    np.testing.assert_array_equal(info["final_obs"][e], o)
                    o, _ = env.reset()
                else:
                    pending[e] = True
            np.testing.assert_array_equal(obs[e], o)
            assert_same_copy(venv.envs[e], env)
    assert ends >= num * 2
    venv.close()


@pytest.mark.parametrize("mode", MODES)
def test_parallel_vec_env_equals_single_parallel_envs(mode):
    num, n = 2, 4
    vec = parallel_vec_env("BearingFormation", num, autoreset_mode=mode, **KWARGS)
    singles = [parallel_env("BearingFormation", **KWARGS) for _ in range(num)]
    obs, _ = vec.reset(seed=5)
    assert obs.shape == (num, n, vec.obs_dim) and vec.state().shape == (num, vec.state_dim)
    for e, env in enumerate(singles):
        o, _ = env.reset(seed=5 + e)
        np.testing.assert_array_equal(obs[e], np.stack(list(o.values())))
    rng = np.random.default_rng(2)
    pending = [False] * num
    for _ in range(45):
        actions = rng.uniform(-1, 1, (num, n, 4))
        obs, rew, term, trunc, info = vec.step(actions)
        assert rew.shape == term.shape == trunc.shape == (num, n)
        for e, env in enumerate(singles):
            if pending[e]:
                o, _ = env.reset()
                pending[e] = False
                np.testing.assert_array_equal(obs[e], np.stack(list(o.values())))
                assert not term[e].any() and not trunc[e].any() and not rew[e].any()
                continue
            o, r, te, tr, _ = env.step({f"quad_{i}": actions[e, i] for i in range(n)})
            np.testing.assert_array_equal(rew[e], list(r.values()))
            assert term[e].all() == te["quad_0"] and trunc[e].all() == tr["quad_0"]
            if te["quad_0"] or tr["quad_0"]:
                if mode == AutoresetMode.SAME_STEP:
                    np.testing.assert_array_equal(info["final_obs"][e],
                                                  np.stack(list(o.values())))
                    o, _ = env.reset()
                else:
                    pending[e] = True
            np.testing.assert_array_equal(obs[e], np.stack(list(o.values())))
    vec.close()


def test_bad_batch_arguments_are_refused():
    with pytest.raises(ValueError, match="num_envs"):
        FormationVectorEnv(BearingFormationEnv, 0)
    venv = FormationVectorEnv(BearingFormationEnv, 2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions shape \(2, 8\) must be \(2, 16\)"):
        venv.step(np.zeros((2, 8)))
    with pytest.raises(ValueError, match="NaN"):
        venv.step(np.full((2, 16), np.nan))
