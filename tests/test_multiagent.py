"""Multi-agent envs: PettingZoo API, same physics as the single envs, routing, links."""

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from pettingzoo.test import parallel_api_test, parallel_seed_test

from multilift.envs import parallel_env, parallel_vec_env
from multilift.envs.multiagent import SYSTEMS
from multilift.envs.systems.acts import ACTSEnv
from multilift.envs.systems.cableteam import CableTeamSystemEnv
from multilift.envs.systems.flycrane import FlyCraneEnv
from multilift.envs.systems.fpr import FprEnv

pytestmark = pytest.mark.integration

#: Systems with a load (their local views gather from the load team's observation);
#: the bearing formation has its own tests (tests/test_formation_env.py).
LOAD_SYSTEMS = sorted(k for k, s in SYSTEMS.items() if s.local_views == "load")

LEVELS = ("thrust_vector", "acceleration", "velocity", "rotor")
SINGLE = {"ACTS": ACTSEnv, "FlyCrane": FlyCraneEnv, "FPR": FprEnv,
          "CableTeam": CableTeamSystemEnv}
PREFIX = {"ACTS": "acts", "FlyCrane": "flycrane", "FPR": "fpr", "CableTeam": "cableteam"}
COMM = {"neighbours": True, "delay_steps": 2, "drop_rate": 0.3}


def short(name, duration=0.3, noise=False):
    """A hover scenario of ``duration`` s (with the paper's mocap noise if asked)."""
    scen = {"base": "hover", "name": f"{PREFIX[name]}/short", "task": {"duration_s": duration}}
    if noise:
        scen["measurement"] = {"rate_hz": 150, "latency_s": 0.005, "position_noise_m": 0.001,
                               "angle_noise_deg": 1.0, "velocity_noise_m_s": 0.01}
    return scen


def assert_same_state(a, b):
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize("name", LOAD_SYSTEMS)
@pytest.mark.parametrize("level", LEVELS)
def test_pettingzoo_api_and_seed(name, level):
    parallel_api_test(parallel_env(name, action_level=level), num_cycles=300)
    parallel_seed_test(lambda: parallel_env(name, action_level=level, communication=COMM,
                                            reward_mix=0.5), num_cycles=300)


@pytest.mark.parametrize("name", LOAD_SYSTEMS)
def test_agents_spaces_state_and_bounds(name):
    env = parallel_env(name, communication=COMM)
    n = env.env.truth.n  # 3, or the cable team's default 4
    assert env.possible_agents == [f"quad_{i}" for i in range(n)] and env.agents == []
    obs, infos = env.reset(seed=3)
    assert env.agents == env.possible_agents and set(infos) == set(env.agents)
    for agent in env.agents:
        space = env.observation_space(agent)
        assert space is env.observation_space(agent)
        assert env.action_space(agent).shape == (3,)
        assert space.contains(obs[agent])
        # Every entry is bounded: velocities by the layout's rate bound, the relative
        # ones (load minus own velocity) by the sum of both.
        assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
        assert np.all(space.high > 0) and np.array_equal(space.low, -space.high)
    np.testing.assert_array_equal(env.state(), env.env._kernel.obs[0])
    rng = np.random.default_rng(0)
    for _ in range(20):
        obs, rew, term, trunc, infos = env.step(
            {a: 0.1 * rng.uniform(-1, 1, 3) for a in env.agents})
        assert all(env.observation_space(a).contains(o) for a, o in obs.items())
        assert len(set(rew.values())) == 1  # shared team reward by default
        assert infos["quad_2"]["termination_code"] == 0
    with pytest.raises(ValueError, match="missing"):
        env.step({"quad_0": np.zeros(3)})
    with pytest.raises(ValueError, match="shape"):
        env.step({a: np.zeros(4) for a in env.possible_agents})


@pytest.mark.parametrize("name", LOAD_SYSTEMS)
def test_same_physics_as_the_single_env(name):
    scen = short(name, duration=0.5, noise=True)
    single = SINGLE[name](scenario=scen, action_level="acceleration")
    multi = parallel_env(name, scenario=scen, action_level="acceleration")
    assert isinstance(multi.env, SINGLE[name])
    obs_s, _ = single.reset(seed=11)
    multi.reset(seed=11)
    rng = np.random.default_rng(1)
    ended = False
    while not ended:
        joint = 0.3 * rng.uniform(-1, 1, 3 * single.truth.n)
        obs_s, r_s, term, trunc, info = single.step(joint)
        _, r_m, term_m, trunc_m, info_m = multi.step(
            {f"quad_{i}": joint[3 * i: 3 * i + 3] for i in range(single.truth.n)})
        assert_same_state(single.physical_state(), multi.env.physical_state())
        np.testing.assert_array_equal(obs_s, multi.state())
        assert all(r == r_s for r in r_m.values())
        assert term_m["quad_1"] == term and trunc_m["quad_0"] == trunc
        assert info_m["quad_0"]["termination_code"] == info["termination_code"]
        assert "termination" not in info_m["quad_0"]
        assert all(np.asarray(v).dtype.kind in "biuf" for v in info_m["quad_0"].values())
        ended = term or trunc
    assert info["termination"] == "time_limit" and multi.agents == []


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_batched_equals_single_parallel_envs(mode):
    num, name = 3, "ACTS"
    # With noise: a copy that the batch resets at NEXT_STEP draws none for that step.
    kwargs = {"scenario": short(name, noise=True), "communication": COMM, "reward_mix": 0.4}
    vec = parallel_vec_env(name, num, autoreset_mode=mode, **kwargs)
    singles = [parallel_env(name, **kwargs) for _ in range(num)]
    obs, _ = vec.reset(seed=5)
    assert obs.shape == (num, 3, vec.obs_dim) and vec.state().shape == (num, 57)
    for e, env in enumerate(singles):
        o, _ = env.reset(seed=5 + e)
        np.testing.assert_array_equal(obs[e], np.stack(list(o.values())))
    rng = np.random.default_rng(2)
    pending = [False] * num
    for _ in range(75):  # 30 steps an episode: several autoresets
        actions = 0.3 * rng.uniform(-1, 1, (num, 3, 3))
        obs, rew, term, trunc, info = vec.step(actions)
        assert rew.shape == term.shape == trunc.shape == (num, 3)
        for e, env in enumerate(singles):
            if pending[e]:  # NEXT_STEP: this step reset the copy
                o, _ = env.reset()
                pending[e] = False
                np.testing.assert_array_equal(obs[e], np.stack(list(o.values())))
                assert not term[e].any() and not trunc[e].any() and not rew[e].any()
                continue
            o, r, te, tr, _ = env.step({f"quad_{i}": actions[e, i] for i in range(3)})
            np.testing.assert_array_equal(rew[e], list(r.values()))
            assert term[e].all() == te["quad_0"] and trunc[e].all() == tr["quad_0"]
            done = te["quad_0"] or tr["quad_0"]
            if done and mode == AutoresetMode.SAME_STEP:
                np.testing.assert_array_equal(info["final_obs"][e], np.stack(list(o.values())))
                o, _ = env.reset()
            assert_same_state(vec.envs[e].physical_state(), env.env.physical_state())
            if done and mode == AutoresetMode.NEXT_STEP:
                pending[e] = True
                continue
            np.testing.assert_array_equal(obs[e], np.stack(list(o.values())))
            np.testing.assert_array_equal(vec.state()[e], env.state())
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((num, 9)))


def test_each_agent_gets_its_own_action_observation_and_reward():
    env = parallel_env("ACTS", action_level="thrust_vector", reward_mix=1.0)
    env.reset(seed=0)
    markers = {f"quad_{i}": np.full(3, (i + 1) / 8) for i in range(3)}
    joint = env.joint_action(markers).reshape(3, 3)
    np.testing.assert_array_equal(joint, [[0.125] * 3, [0.25] * 3, [0.375] * 3])
    # Only quad_1 pushes along +x: it moves fastest along x, and only its reward drops.
    push = {a: np.zeros(3) for a in env.possible_agents}
    push["quad_1"] = np.array([0.3, 0.0, 0.0])
    for _ in range(10):
        obs, rew, _, _, _ = env.step(push)
    vel = env.env.physical_state()["quad_vel"]
    assert np.argmax(vel[:, 0]) == 1
    width = env.env.reward_widths["effort"]
    assert rew["quad_0"] == rew["quad_2"] == 1.0
    assert rew["quad_1"] == pytest.approx(np.exp(-0.09 / width))
    # Each agent's own-state block is its own quadrotor's (ideal sensing: no noise).
    state = env.env.physical_state()
    reach = max(c.length + np.linalg.norm(c.anchor) for c in env.env.config.cables)
    lay = env.team.local
    for i in range(3):
        o = obs[f"quad_{i}"]
        rel = lay.gather[i].tolist().index(lay.state_index[i][0])
        np.testing.assert_allclose(o[rel: rel + 3], (state["quad_pos"][i] - state["load_pos"])
                                   / reach, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(o[rel + 3: rel + 6], state["quad_vel"][i], rtol=1e-5,
                                   atol=1e-6)
        np.testing.assert_allclose(o[rel + 6: rel + 9], state["load_vel"]
                                   - state["quad_vel"][i], rtol=1e-5, atol=1e-6)


def test_communication_delay():
    k = 3
    env = parallel_env("ACTS", communication={"neighbours": True, "delay_steps": k})
    obs, _ = env.reset(seed=0)
    lay = env.team.local
    base, s = lay.gather.shape[1], lay.state_width
    history = [env.team.local.agent_states(env.state()[None])[0]]
    rng = np.random.default_rng(0)
    for t in range(1, 15):
        obs, *_ = env.step({a: 0.2 * rng.uniform(-1, 1, 3) for a in env.agents})
        history.append(env.team.local.agent_states(env.state()[None])[0])
        sent = history[max(0, t - k)]
        for i in range(3):
            got = obs[f"quad_{i}"][base:].reshape(2, s)
            np.testing.assert_allclose(got[0], sent[(i + 1) % 3], rtol=0, atol=0)
            np.testing.assert_allclose(got[1], sent[(i + 2) % 3], rtol=0, atol=0)
    assert not np.array_equal(history[-1], history[-1 - k])  # the delay is visible


def _received_series(seed, drop_rate, steps=60):
    env = parallel_env("ACTS", communication={"neighbours": True, "drop_rate": drop_rate})
    obs, _ = env.reset(seed=seed)
    base = env.team.local.gather.shape[1]
    rng = np.random.default_rng(0)
    series = [np.stack([obs[a][base:] for a in env.possible_agents])]
    for _ in range(steps):
        obs, *_ = env.step({a: 0.2 * rng.uniform(-1, 1, 3) for a in env.agents})
        series.append(np.stack([obs[a][base:] for a in env.possible_agents]))
    return np.array(series), env.team.local.state_width


def test_communication_drops_hold_the_last_value_and_follow_the_seed():
    lost, s = _received_series(0, 1.0)
    assert (lost == lost[0]).all()  # every message lost: the handshake value is held
    series, s = _received_series(0, 0.5)
    links = series.reshape(series.shape[0], 3, 2, s)
    changed = np.any(np.diff(links, axis=0) != 0, axis=-1)  # (steps, receiver, sender)
    assert 0.35 < changed.mean() < 0.65
    again, _ = _received_series(0, 0.5)
    other, _ = _received_series(1, 0.5)
    np.testing.assert_array_equal(series, again)
    assert not np.array_equal(np.diff(series, axis=0) != 0, np.diff(other, axis=0) != 0)
    perfect, _ = _received_series(0, 0.0)
    assert np.any(np.diff(perfect.reshape(-1, 3, 2, s), axis=0) != 0, axis=-1).all()


def test_invalid_options_are_named():
    with pytest.raises(ValueError, match="reward_mix"):
        parallel_env("ACTS", reward_mix=1.5)
    with pytest.raises(ValueError, match="drop_rate"):
        parallel_env("ACTS", communication={"drop_rate": 2})
    with pytest.raises(ValueError, match="unknown"):
        parallel_env("ACTS", communication={"latency": 1})
    with pytest.raises(ValueError, match="NoSuchTeam"):
        parallel_env("NoSuchTeam")
