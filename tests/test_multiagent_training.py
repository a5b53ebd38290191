"""Multi-agent training: the (copy, agent) row adapter, the centralized critic, and
`multilift train --multi-agent` round-tripping through `multilift bench --policy`."""

import json

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.vector import AutoresetMode

pytest.importorskip("stable_baselines3")

from multilift.envs import parallel_vec_env  # noqa: E402
from multilift.envs.multiagent.rows import RowLayout, layout_of  # noqa: E402
from multilift.training.ma_vec_env import (  # noqa: E402
    CentralCriticPolicy,
    MultiAgentVecEnv,
)
from multilift.training.sb3 import train_from_config  # noqa: E402

pytestmark = pytest.mark.integration

SHORT = {"base": "hover", "task": {"kind": "hover", "duration_s": 0.05}}


class MarkerTeams:
    """A fake batched multi-agent env whose every entry names its copy and agent.

    Observation of agent i of copy e: 100 e + i + 0.01 k (k the column); reward
    10 e + i; state of copy e: -e. Copy 1 ends (truncated) at every step, copy 0 never.
    """

    autoreset_mode = AutoresetMode.SAME_STEP

    def __init__(self, num_envs=2, n_agents=3, obs_dim=4, act_dim=2):
        self.num_envs, self.n_agents, self.obs_dim, self.act_dim = (num_envs, n_agents,
                                                                    obs_dim, act_dim)
        self.single_agent_action_space = gym.spaces.Box(-1, 1, (act_dim,), np.float32)
        self.envs = [object() for _ in range(num_envs)]
        self.seen = None
        self.steps = 0

    def _obs(self, shift=0.0):
        e = np.arange(self.num_envs)[:, None, None]
        i = np.arange(self.n_agents)[None, :, None]
        k = np.arange(self.obs_dim)[None, None, :]
        return (100.0 * e + i + 0.01 * k + shift).astype(np.float32)

    def state(self):
        return -np.arange(self.num_envs, dtype=np.float32)[:, None] * np.ones((1, 2), np.float32)

    def reset(self, seed=None, options=None):
        return self._obs(), {}

    def step(self, actions):
        self.seen = actions.copy()
        self.steps += 1
        e = np.arange(self.num_envs)[:, None]
        i = np.arange(self.n_agents)[None, :]
        rewards = 10.0 * e + i + 0.0 * actions[..., 0]
        truncated = np.zeros((self.num_envs, self.n_agents), bool)
        truncated[1] = True
        info = {"final_obs": self._obs(shift=0.5), "final_state": self.state() - 7.0,
                "_final_obs": truncated[:, 0], "termination": ["none", "duration"]}
        return (self._obs(), rewards, np.zeros_like(truncated), truncated, info)

    def close(self):
        pass


def _marker_adapter(**layout):
    inner = MarkerTeams()
    low = np.full((3, 4), -1e3, np.float32)
    space = gym.spaces.Box(-10.0, 10.0, (2,), np.float32)
    return inner, MultiAgentVecEnv(inner, RowLayout(3, low, -low, space, **layout))


def test_rows_route_each_agents_observation_reward_and_action():
    inner, vec = _marker_adapter()
    assert vec.num_envs == 6 and vec.observation_space.shape == (4,)
    obs = vec.reset()
    for row in range(6):
        e, i = divmod(row, 3)
        np.testing.assert_allclose(obs[row], 100 * e + i + 0.01 * np.arange(4), rtol=1e-6)
    actions = np.arange(12, dtype=np.float32).reshape(6, 2)  # row r acts (2r, 2r + 1)
    obs, rewards, dones, infos = vec.step(actions)
    for row in range(6):
        e, i = divmod(row, 3)
        np.testing.assert_array_equal(inner.seen[e, i], actions[row])
        assert rewards[row] == 10 * e + i
        assert dones[row] == (e == 1)
    for row in (3, 4, 5):  # copy 1 ended: each row has its own agent's last observation
        i = row - 3
        np.testing.assert_allclose(infos[row]["terminal_observation"],
                                   100 + i + 0.5 + 0.01 * np.arange(4), rtol=1e-6)
        assert infos[row]["TimeLimit.truncated"] is True
        assert infos[row]["termination"] == "duration"
    assert all("terminal_observation" not in infos[r] for r in (0, 1, 2))


def test_rows_append_agent_id_and_global_state():
    _, vec = _marker_adapter(agent_id=True, state=True)
    assert vec.observation_space.shape == (4 + 3 + 2,)
    assert vec.layout.actor_columns == 7
    obs = vec.reset()
    for row in range(6):
        e, i = divmod(row, 3)
        np.testing.assert_array_equal(obs[row, 4:7], np.eye(3)[i])
        np.testing.assert_array_equal(obs[row, 7:], [-e, -e])
    _, _, _, infos = vec.step(np.zeros((6, 2), np.float32))
    np.testing.assert_array_equal(infos[4]["terminal_observation"][7:], [-8, -8])


def test_real_rows_are_the_batched_envs_local_observations_and_rewards():
    """Agents with different actions get different rewards (reward_mix > 0) on their rows."""
    kwargs = {"scenario": SHORT, "action_level": "velocity", "fidelity": "rigid_body",
              "reward_mix": 0.5}
    ref = parallel_vec_env("ACTS", 2, autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
    inner = parallel_vec_env("ACTS", 2, autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
    vec = MultiAgentVecEnv(inner, layout_of(inner.team, inner.state_space, {}), seed=5)
    local, _ = ref.reset(seed=5)
    np.testing.assert_array_equal(vec.reset(), local.reshape(6, -1))
    actions = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.9, 0.3]] * 2, np.float32)
    for _ in range(5):  # 0.05 s at 100 Hz
        local, rewards, term, trunc, info = ref.step(actions.reshape(2, 3, 3))
        obs, r, dones, infos = vec.step(actions)
        np.testing.assert_array_equal(r, rewards.reshape(-1).astype(np.float32))
        np.testing.assert_array_equal(dones, (term | trunc).reshape(-1))
        np.testing.assert_array_equal(obs, local.reshape(6, -1))
    assert r[0] > r[1] > r[2]  # agent 0 spends least effort: its own reward is highest
    assert dones.all()  # 0.05 s: every team ended (and restarted) together
    np.testing.assert_array_equal(infos[4]["terminal_observation"], info["final_obs"][1, 1])
    vec.close()
    ref.close()


def test_central_critic_actor_ignores_the_state_columns():
    from stable_baselines3 import PPO

    kwargs = {"scenario": SHORT, "action_level": "velocity", "fidelity": "rigid_body"}
    inner = parallel_vec_env("ACTS", 1, autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
    layout = layout_of(inner.team, inner.state_space, {"centralized_critic": True})
    vec = MultiAgentVecEnv(inner, layout, seed=0)
    model = PPO(CentralCriticPolicy, vec, n_steps=8, batch_size=24, device="cpu", seed=0,
                policy_kwargs={"actor_columns": layout.actor_columns, "net_arch": [16]})
    obs = vec.reset()
    other = obs.copy()
    other[:, layout.actor_columns:] += 0.3  # another global state
    a1, _ = model.predict(obs, deterministic=True)
    a2, _ = model.predict(other, deterministic=True)
    np.testing.assert_array_equal(a1, a2)
    import torch as th

    with th.no_grad():
        v1 = model.policy.predict_values(th.as_tensor(obs))
        v2 = model.policy.predict_values(th.as_tensor(other))
    assert not th.allclose(v1, v2)  # the critic does see it
    vec.close()


def _config(tmp_path, **multi_agent):
    cfg = {
        "env_id": "multilift/ACTS-v1",
        "env_kwargs": {"scenario": "acts/hover", "action_level": "velocity",
                       "fidelity": "rigid_body"},
        "multi_agent": {"system": "ACTS", **multi_agent},
        "algorithm_kwargs": {"n_steps": 16, "batch_size": 48, "n_epochs": 1,
                             "policy_kwargs": {"net_arch": [8]}},
        "total_timesteps": 96, "n_envs": 2, "checkpoint_every": 48,
        "eval_seeds": [1000], "out_dir": str(tmp_path / "run"),
    }
    path = tmp_path / "train.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_multi_agent_training_round_trips_through_bench(tmp_path):
    from multilift.cli import main
    from multilift.evaluation.runner import run_benchmark

    path = _config(tmp_path, centralized_critic=True, agent_id=True,
                   communication={"delay_steps": 1})
    assert main(["train", str(path)]) == 2  # the block needs --multi-agent
    assert main(["train", "--multi-agent", str(path)]) == 0
    run = tmp_path / "run"
    record = json.loads((run / "run.json").read_text())
    assert record["multi_agent"]["system"] == "ACTS"
    assert record["multi_agent"]["centralized_critic"] is True
    assert record["trained_timesteps"] == 96
    assert (run / "checkpoints" / "latest.zip").is_file()
    assert (run / "eval.csv").read_text().count("\n") >= 2
    doc = run_benchmark(out_dir=tmp_path / "bench", seeds=[2], policy_path=str(run),
                        controllers=["backstepping-decentralized"], progress=False)
    rows = {r["controller"]: r["metrics"] for r in doc["runs"]}
    assert set(rows) == {"backstepping-decentralized", "policy:run"}
    # An untrained shared policy lets the load drift; the classical one holds it.
    assert rows["policy:run"]["crashed"] or rows["policy:run"]["rms_position_error_m"] > 0.01
    assert rows["backstepping-decentralized"]["rms_position_error_m"] < 0.01


def test_multi_agent_resume_continues(tmp_path):
    path = _config(tmp_path)
    train_from_config(path, progress=False, multi_agent=True)
    cfg = yaml.safe_load(path.read_text())
    cfg["total_timesteps"] = 192
    path.write_text(yaml.safe_dump(cfg))
    train_from_config(path, resume=True, progress=False, multi_agent=True)
    record = json.loads((tmp_path / "run" / "run.json").read_text())
    assert record["trained_timesteps"] == 192


@pytest.mark.parametrize(("block", "over", "match"), [
    (None, {}, "no multi_agent block"),
    ({"system": "FlyCrane"}, {}, "env_id"),
    ({"system": "ACTS", "centralized_critic": True}, {"algorithm": "SAC"}, "PPO"),
    ({"system": "ACTS"}, {"vec_env": "dummy"}, "batched"),
    ({"system": "ACTS", "communication": {"drop": 1}}, {}, "unknown"),
    ({"system": "Swarm"}, {}, "system"),
])
def test_bad_multi_agent_configs_say_what_is_wrong(tmp_path, block, over, match):
    cfg = {"env_id": "multilift/ACTS-v1", "total_timesteps": 10,
           "out_dir": str(tmp_path / "run"), **over}
    if block is not None:
        cfg["multi_agent"] = block
    path = tmp_path / "train.yaml"
    path.write_text(yaml.safe_dump(cfg))
    with pytest.raises(ValueError, match=match):
        train_from_config(path, progress=False, multi_agent=True)


def test_a_lost_agent_s_row_goes_on_until_its_team_ends():
    """The lost quadrotor's row earns 0 and is not done while its team flies on."""
    scenario = {"base": "fault-quad-lost", "task": {"duration_s": 0.05}, "faults": [
        {"kind": "motor", "quadrotor": 0, "start_time_s": 0.0, "thrust_scale": 0.0}]}
    inner = parallel_vec_env("ACTS", 1, autoreset_mode=AutoresetMode.SAME_STEP,
                             scenario=scenario, action_level="velocity")
    vec = MultiAgentVecEnv(inner, layout_of(inner.team, inner.state_space, {}), seed=0)
    vec.reset()
    for step in range(5):  # 0.05 s at 100 Hz: the team's time limit at the last
        _, r, dones, infos = vec.step(np.zeros((3, 3), np.float32))
        assert r[0] == 0.0 and np.all(r[1:] > 0.0)
        assert dones.tolist() == [step == 4] * 3
    assert all(row["TimeLimit.truncated"] for row in infos)
    vec.close()
