"""Training: the SB3 adapter over the batched env, and `multilift train` end to end."""

import json

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.env_checker import check_env  # noqa: E402

from multilift.training.sb3 import load_train_config, train_from_config  # noqa: E402
from multilift.training.vec_env import BatchedVecEnv  # noqa: E402

pytestmark = pytest.mark.integration


def test_batched_vec_env_autoresets_like_sb3():
    vec = BatchedVecEnv("multilift/ACTS-v0", 3, seed=0,
                        scenario={"base": "hover", "task": {"kind": "hover", "duration_s": 0.05}})
    obs = vec.reset()
    assert obs.shape == (3, vec.observation_space.shape[0])
    actions = np.zeros((3, vec.action_space.shape[0]), dtype=np.float32)
    for _ in range(10):
        obs, rewards, dones, infos = vec.step(actions)
        if dones.any():
            break
    assert dones.all()  # all three reach the 0.05 s limit together
    for info in infos:
        assert info["TimeLimit.truncated"] is True
        assert info["terminal_observation"].shape == obs.shape[1:]
        assert not np.array_equal(info["terminal_observation"], obs[0])
    vec.close()


def test_train_writes_model_config_and_versions(tmp_path):
    cfg = {
        "env_id": "multilift/ACTS-v0",
        "env_kwargs": {"scenario": "acts/hover", "fidelity": "ideal_thrust"},
        "algorithm": "PPO",
        "algorithm_kwargs": {"n_steps": 64, "batch_size": 64, "n_epochs": 1},
        "total_timesteps": 128,
        "n_envs": 2,
        "out_dir": str(tmp_path / "run"),
    }
    path = tmp_path / "train.yaml"
    path.write_text(yaml.safe_dump(cfg))
    model_path = train_from_config(path)
    assert model_path.exists()
    saved = json.loads((tmp_path / "run" / "config.json").read_text())
    assert saved["n_envs"] == 2 and saved["vec_env"] == "batched"
    assert "mujoco" in json.loads((tmp_path / "run" / "versions.json").read_text())["versions"]
    train_from_config(path, resume=True)


def test_bad_train_config_names_the_field(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"algorithm": "PPO", "n_envz": 2}))
    with pytest.raises(ValueError, match="n_envz"):
        load_train_config(path)


def test_single_env_passes_sb3_checker():
    import gymnasium as gym

    check_env(gym.make("multilift/ACTS-v0").unwrapped, warn=False)


def test_bench_evaluates_a_trained_policy_on_the_baseline_path(tmp_path):
    from multilift.evaluation.runner import run_benchmark

    cfg = {
        "env_id": "multilift/ACTS-v0",
        "env_kwargs": {"scenario": "acts/hover", "action_level": "thrust_vector"},
        "algorithm_kwargs": {"n_steps": 64, "batch_size": 64, "n_epochs": 1},
        "total_timesteps": 64, "n_envs": 1, "out_dir": str(tmp_path / "run"),
    }
    path = tmp_path / "train.yaml"
    path.write_text(yaml.safe_dump(cfg))
    model_path = train_from_config(path)
    doc = run_benchmark(out_dir=tmp_path / "bench", scenarios=["acts/hover"], seeds=1,
                        policy_path=str(model_path), progress=False)
    assert doc["config"]["policy"] == str(model_path)
    (run,) = doc["runs"]
    assert run["scenario"] == "acts/hover" and run["controller"] == "policy:model.zip"
    # An untrained policy does not hold the load: the metrics show it, they do not crash.
    assert run["metrics"]["crashed"] or run["metrics"]["rms_position_error_m"] > 0.01
