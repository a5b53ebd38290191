"""`multilift train --backend rllib`: RLlib PPO on the ACTS multi-agent env, on a local Ray
of 2 CPUs; its checkpoint restores and its policy flies in `multilift bench --policy`.

Opt-in set ``-m distributed`` (``./run test-distributed``), skipped where Ray is absent.
"""

import json

import numpy as np
import pytest
import yaml

ray = pytest.importorskip("ray")
pytest.importorskip("ray.rllib")

from multilift.cli import main  # noqa: E402
from multilift.envs import parallel_env  # noqa: E402
from multilift.evaluation.rllib_policy import load_rllib_policy  # noqa: E402
from multilift.evaluation.runner import run_benchmark  # noqa: E402
from multilift.training.rllib import (  # noqa: E402
    RLlibTrainConfig,
    build_algorithm,
    team_policy,
    train_rllib,
)
from multilift.training.rllib_env import TeamMultiAgentEnv  # noqa: E402

pytestmark = [pytest.mark.distributed, pytest.mark.integration]

SHORT = {"base": "hover", "task": {"kind": "hover", "duration_s": 0.5}}
ENV_KWARGS = {"scenario": SHORT, "action_level": "velocity", "fidelity": "rigid_body"}




def _config(tmp_path, name="run", **over):
    cfg = {
        "env_id": "multilift/ACTS-v1", "env_kwargs": ENV_KWARGS,
        "multi_agent": {"system": "ACTS"}, "policies": "shared",
        "algorithm_kwargs": {"train_batch_size_per_learner": 200, "minibatch_size": 100,
                             "num_epochs": 1},
        "model": {"fcnet_hiddens": [16]}, "num_env_runners": 1,
        "total_timesteps": 400, "checkpoint_every": 200, "eval_every": 200,
        "eval_seeds": [1000], "out_dir": str(tmp_path / name), **over,
    }
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_wrapper_mends_rllibs_pettingzoo_wrapper():
    par = parallel_env("ACTS", render_mode="rgb_array", **ENV_KWARGS)
    env = TeamMultiAgentEnv(par)
    assert par.agents == []  # the constructor did not reset (RLlib's own does, unseeded)
    assert sorted(env.observation_space) == ["quad_0", "quad_1", "quad_2"]
    obs, _ = env.reset(seed=3)
    assert set(obs) == {"quad_0", "quad_1", "quad_2"}
    assert env.observation_space["quad_1"].contains(obs["quad_1"])
    _, _, term, trunc, _ = env.step({a: np.zeros(3, np.float32) for a in obs})
    assert term["__all__"] is False and trunc["__all__"] is False
    frame = env.render()  # PettingZoo's render() without the argument RLlib's passes
    assert frame.ndim == 3 and frame.shape[2] == 3
    env.close()


def test_ppo_trains_checkpoints_restores_resumes_and_flies_in_bench(local_ray, tmp_path,
                                                                   monkeypatch):
    path = _config(tmp_path)
    assert main(["train", "--backend", "rllib", str(path)]) == 0
    run = tmp_path / "run"
    record = json.loads((run / "run.json").read_text())
    assert record["backend"] == "rllib" and record["trained_timesteps"] >= 400
    assert record["policies"] == dict.fromkeys(["quad_0", "quad_1", "quad_2"], "shared")
    assert (run / "eval.csv").read_text().count("\n") >= 3  # header, 200 steps, the end
    latest = run / "checkpoints" / "latest"
    # The checkpoint restores: a fresh algorithm restored from it acts as the saved policy.
    cfg = RLlibTrainConfig.model_validate(yaml.safe_load(path.read_text()))
    saved = load_rllib_policy(run / "model", record["policies"])
    rows = np.random.default_rng(0).uniform(-1, 1, (3,) + saved.observation_space.shape)
    algo = build_algorithm(cfg, record["policies"])
    try:
        fresh = team_policy(algo, record["policies"]).actions(rows)
        algo.restore_from_path(str(latest.resolve()))
        restored = team_policy(algo, record["policies"]).actions(rows)
    finally:
        algo.stop()
    np.testing.assert_array_equal(restored, saved.actions(rows))
    assert not np.array_equal(fresh, restored)  # the restore did change the weights
    # --resume continues from the checkpoint to the new total.
    data = yaml.safe_load(path.read_text())
    data["total_timesteps"] = 800
    path.write_text(yaml.safe_dump(data))
    train_rllib(path, resume=True, progress=False)
    assert json.loads((run / "run.json").read_text())["trained_timesteps"] >= 800
    # The trained policy flies beside the decentralized baseline in the benchmark (given
    # as a relative path, as on a command line).
    monkeypatch.chdir(tmp_path)
    doc = run_benchmark(out_dir=tmp_path / "bench", seeds=[2], policy_path="run",
                        scenarios=["acts/hover"], controllers=["backstepping-decentralized"],
                        progress=False)
    rows_by = {r["controller"]: r["metrics"] for r in doc["runs"]}
    assert set(rows_by) == {"backstepping-decentralized", "policy:run"}
    assert rows_by["backstepping-decentralized"]["rms_position_error_m"] < 0.01
    assert np.isfinite(rows_by["policy:run"]["rms_position_error_m"])


def test_independent_policies_one_module_per_quadrotor(local_ray, tmp_path):
    path = _config(tmp_path, name="indep", policies="independent", total_timesteps=200,
                   eval_every=10_000)
    model = train_rllib(path, progress=False)
    record = json.loads((tmp_path / "indep" / "run.json").read_text())
    assert record["policies"] == {a: a for a in ("quad_0", "quad_1", "quad_2")}
    policy = load_rllib_policy(model, record["policies"])
    assert sorted(policy.modules) == ["quad_0", "quad_1", "quad_2"]
    rows = np.zeros((3,) + policy.observation_space.shape, np.float32)
    acts = policy.actions(rows)  # three networks: different actions on the same row
    assert not np.array_equal(acts[0], acts[1])


@pytest.mark.parametrize(("over", "match"), [
    ({"multi_agent": {"system": "ACTS", "agent_id": True}}, "policies: independent"),
    ({"multi_agent": {"system": "FlyCrane"}}, "env_id"),
    ({"policies": "each"}, "policies"),
    ({"algorithm_kwargs": {"learning_rate_typo": 1.0}}, "learning_rate_typo"),
])
def test_bad_rllib_configs_say_what_is_wrong(local_ray, tmp_path, over, match):
    with pytest.raises(ValueError, match=match):
        train_rllib(_config(tmp_path, **over), progress=False)


def test_resume_without_checkpoint_and_ray_on_sb3_are_refused(tmp_path, capsys):
    assert main(["train", "--backend", "rllib", "--resume", str(_config(tmp_path))]) == 2
    assert "no checkpoint" in capsys.readouterr().err
    assert main(["train", "--ray", "auto", str(_config(tmp_path))]) == 2
    assert "--backend rllib" in capsys.readouterr().err
