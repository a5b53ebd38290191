"""The MARL libraries as shipped on the multi-agent envs (the ``[marl]`` extra).

TorchRL's ``check_env_specs`` and rollouts on the compiled batch (:class:`TeamBatchEnv`) of
every batched system and on TorchRL's ``PettingZooWrapper`` of every system, partial
resets, seeding, a short BenchMARL MAPPO run, and SuperSuit's vectorisation into SB3 PPO.

Opt-in set ``-m marl`` (``./run test-marl``), skipped where the extra is absent.
"""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")
pytest.importorskip("tensordict")

from torchrl.envs.utils import check_env_specs  # noqa: E402

from multilift.envs import parallel_vec_env  # noqa: E402
from multilift.envs.multiagent import SYSTEMS  # noqa: E402
from multilift.marl.torchrl_env import GROUP, TeamBatchEnv, pettingzoo_env  # noqa: E402

pytestmark = [pytest.mark.marl, pytest.mark.integration]

BATCHED = sorted(SYSTEMS)  # every system's batch: the formation's too


@pytest.mark.parametrize("name", BATCHED)
def test_the_batch_passes_check_env_specs_and_rolls_out(name):
    env = TeamBatchEnv(name, 3, seed=0, max_cycles=4)
    check_env_specs(env)
    n = env.venv.n_agents
    td = env.rollout(10, break_when_any_done=False)
    assert td[GROUP, "observation"].shape == (3, 10, n, env.venv.obs_dim)
    assert td["next", GROUP, "reward"].shape == (3, 10, n, 1)
    assert td["state"].shape == (3, 10, env.venv.state_dim)
    assert env.group_map == {GROUP: [f"quad_{i}" for i in range(n)]}
    # Every team truncates after 4 periods and TorchRL resets it: episodes of 4 steps.
    ends = td["next", "truncated"][..., 0]
    assert ends.any(0).tolist() == [False, False, False, True] * 2 + [False, False]
    assert torch.equal(td["next", GROUP, "done"].all(-2), td["next", "done"])
    env.close()


def test_the_batch_equals_parallel_vec_env_step_for_step():
    """Same seed, same actions: the TorchRL env's tensors are the batch's arrays."""
    env, venv = TeamBatchEnv("ACTS", 2, seed=3), parallel_vec_env("ACTS", 2)
    local, _ = venv.reset(seed=3)
    td = env.reset()
    rng = np.random.default_rng(0)
    for _ in range(3):
        np.testing.assert_array_equal(td[GROUP, "observation"].numpy(), local)
        np.testing.assert_array_equal(td["state"].numpy(), venv.state())
        action = rng.uniform(-1, 1, (2, venv.n_agents, venv.act_dim)).astype(np.float32)
        td[GROUP, "action"] = torch.from_numpy(action)
        td = env.step(td)["next"]
        local, reward, _, _, _ = venv.step(action)
        np.testing.assert_allclose(td[GROUP, "reward"][..., 0].numpy(), reward, rtol=1e-6)


@pytest.mark.parametrize("name", ["ACTS", "BearingFormation"])
def test_a_reset_mask_resets_only_the_chosen_teams(name):
    env = TeamBatchEnv(name, 3, seed=0)
    first = env.reset()
    zero = first.clone()
    zero[GROUP, "action"] = torch.zeros(env.full_action_spec[GROUP, "action"].shape)
    after = env.step(zero)["next"]
    mask = torch.tensor([[False], [True], [False]])
    reset = env.reset(after.clone().set("_reset", mask))
    obs = reset[GROUP, "observation"]
    assert torch.equal(obs[0], after[GROUP, "observation"][0])  # kept flying
    assert torch.equal(obs[2], after[GROUP, "observation"][2])
    assert not torch.equal(obs[1], after[GROUP, "observation"][1])
    # Team 1 restarted from a new episode of its own generator, as the batch does it.
    ref = parallel_vec_env(name, 3)
    ref.reset(seed=0)
    ref.step(np.zeros((3, ref.n_agents, ref.act_dim)))
    np.testing.assert_array_equal(obs[1].numpy(), ref.reset_copies(np.array([1]))[0])
    # ... and steps at once (not reset again by the batch's autoreset).
    after = env.step(reset.set((GROUP, "action"), zero[GROUP, "action"]))["next"]
    assert after[GROUP, "reward"].gt(0).all()


def test_the_same_seed_gives_the_same_rollout():
    def rollout(seed):
        env = TeamBatchEnv("FlyCrane", 2, seed=seed)
        torch.manual_seed(0)
        return env.rollout(5)

    a, b, c = rollout(7), rollout(7), rollout(8)
    assert torch.equal(a["next", GROUP, "observation"], b["next", GROUP, "observation"])
    assert not torch.equal(a[GROUP, "observation"], c[GROUP, "observation"])


@pytest.mark.parametrize("bad", [{"autoreset_mode": "same_step"}])
def test_the_batch_refuses_its_own_autoreset(bad):
    with pytest.raises(ValueError, match="autoreset_mode"):
        TeamBatchEnv("ACTS", 2, **bad)


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_torchrl_pettingzoo_wrapper_of_every_system(name):
    env = pettingzoo_env(name, seed=0, max_cycles=3)
    check_env_specs(env)
    td = env.rollout(7, break_when_any_done=False)
    assert td["next", "truncated"][:, 0].tolist() == [False, False, True] * 2 + [False]
    assert "termination_code" in td["next", GROUP, "info"].keys()
    assert td["state"].shape[-1] == env.observation_spec["state"].shape[-1]


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_benchmarl_tasks_build_their_envs(name):
    pytest.importorskip("benchmarl")
    from multilift.marl.benchmarl_tasks import MultiliftTask

    task = MultiliftTask[name.upper()].get_from_yaml()
    env = task.get_env_fun(num_envs=2, continuous_actions=True, seed=0, device="cpu")()
    assert tuple(env.batch_size) == (2,)
    assert task.group_map(env) == {GROUP: list(env.group_map[GROUP])}
    assert list(task.observation_spec(env)[GROUP].keys()) == ["observation"]
    assert "state" in task.state_spec(env).keys()
    assert task.max_steps(env) == task.config["max_cycles"]
    with pytest.raises(ValueError, match="continuous"):
        task.get_env_fun(num_envs=2, continuous_actions=False, seed=0, device="cpu")


def test_benchmarl_task_config_refuses_an_unknown_key(tmp_path):
    pytest.importorskip("benchmarl")
    from multilift.marl.benchmarl_tasks import MultiliftTask

    path = tmp_path / "task.yaml"
    path.write_text("max_cycles: 10\nmax_steps: 3\n")
    with pytest.raises(TypeError, match="max_steps"):
        MultiliftTask.ACTS.get_from_yaml(str(path))


@pytest.mark.parametrize("name", ["ACTS", "BearingFormation"])
def test_a_short_benchmarl_mappo_run(name, tmp_path):
    pytest.importorskip("benchmarl")
    from benchmarl.algorithms import MappoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models.mlp import MlpConfig

    from multilift.marl.benchmarl_tasks import MultiliftTask

    task = MultiliftTask[name.upper()].get_from_yaml()
    task.config["max_cycles"] = 20
    cfg = ExperimentConfig.get_from_yaml()
    cfg.max_n_frames, cfg.on_policy_collected_frames_per_batch = 200, 100
    cfg.on_policy_n_envs_per_worker, cfg.on_policy_minibatch_size = 2, 50
    cfg.on_policy_n_minibatch_iters = 1
    cfg.evaluation, cfg.render, cfg.loggers, cfg.create_json = False, False, [], False
    cfg.save_folder, cfg.checkpoint_at_end = str(tmp_path), False
    experiment = Experiment(task=task, algorithm_config=MappoConfig.get_from_yaml(),
                            model_config=MlpConfig.get_from_yaml(),
                            critic_model_config=MlpConfig.get_from_yaml(), seed=0, config=cfg)
    before = [p.detach().clone() for p in experiment.policy.parameters()]
    experiment.run()
    assert experiment.total_frames == 200 and experiment.n_iters_performed == 2
    after = list(experiment.policy.parameters())
    assert any(not torch.equal(b, a) for b, a in zip(before, after, strict=True))


def test_supersuit_vectorisation_into_sb3_ppo():
    ss = pytest.importorskip("supersuit")
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import VecMonitor

    from multilift.envs import parallel_env

    vec = ss.pettingzoo_env_to_vec_env_v1(parallel_env("ACTS", max_cycles=20))
    vec = ss.concat_vec_envs_v1(vec, 2, num_cpus=0, base_class="stable_baselines3")
    # Unseeded: SuperSuit 3.11's ConcatVecEnv has no seed(), which SB3's seeding calls.
    model = sb3.PPO("MlpPolicy", VecMonitor(vec), n_steps=64, batch_size=64, n_epochs=1,
                    device="cpu")
    model.learn(total_timesteps=384)
    assert model.num_timesteps >= 384
    vec.close()


def test_supersuit_normalize_obs_accepts_every_system():
    ss = pytest.importorskip("supersuit")
    from multilift.envs import parallel_env
    from multilift.envs.multiagent import SYSTEMS

    for name in sorted(SYSTEMS):
        env = ss.normalize_obs_v0(parallel_env(name, max_cycles=5))
        observations, _ = env.reset(seed=0)
        assert all(np.all((obs >= 0.0) & (obs <= 1.0)) for obs in observations.values()), name
        env.close()
