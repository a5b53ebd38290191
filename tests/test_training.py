"""Training: the SB3 adapter over the batched env, and `multilift train` end to end."""

import json

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.env_checker import check_env  # noqa: E402

from multilift.training.sb3 import (  # noqa: E402
    load_train_config,
    read_learning_curve,
    train_from_config,
)
from multilift.training.vec_env import BatchedVecEnv  # noqa: E402

pytestmark = pytest.mark.integration


def test_batched_vec_env_autoresets_like_sb3():
    vec = BatchedVecEnv("multilift/ACTS-v1", 3, seed=0,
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
        "env_id": "multilift/ACTS-v1",
        "env_kwargs": {"scenario": "acts/hover", "fidelity": "ideal_thrust"},
        "algorithm": "PPO",
        "algorithm_kwargs": {"n_steps": 64, "batch_size": 64, "n_epochs": 1},
        "total_timesteps": 128,
        "n_envs": 2,
        "out_dir": str(tmp_path / "run"),
    }
    path = tmp_path / "train.yaml"
    path.write_text(yaml.safe_dump(cfg))
    model_path = train_from_config(path, progress=False)
    assert model_path.exists()
    record = json.loads((tmp_path / "run" / "run.json").read_text())
    assert record["env_id"] == "multilift/ACTS-v1"
    assert record["env_kwargs"] == {"scenario": "acts/hover", "fidelity": "ideal_thrust"}
    assert record["config"]["n_envs"] == 2 and record["config"]["vec_env"] == "batched"
    assert record["trained_timesteps"] == 128 and "mujoco" in record["versions"]
    assert "numba" in record["threads"] and "torch" in record["threads"]
    curve = read_learning_curve(tmp_path / "run")
    assert curve[-1]["timesteps"] == 128 and curve[-1]["rms_position_error_m"] > 0
    assert (tmp_path / "run" / "checkpoints" / "latest.zip").is_file()


def test_resume_continues_the_saved_model(tmp_path, monkeypatch):
    from stable_baselines3 import PPO

    cfg = {
        "env_id": "multilift/ACTS-v1",
        "env_kwargs": {"scenario": "acts/hover", "fidelity": "ideal_thrust"},
        "algorithm": "PPO",
        "algorithm_kwargs": {"n_steps": 64, "batch_size": 64, "n_epochs": 1},
        "total_timesteps": 128,
        "n_envs": 2,
        "out_dir": str(tmp_path / "run"),
    }
    path = tmp_path / "train.yaml"
    path.write_text(yaml.safe_dump(cfg))
    with pytest.raises(ValueError, match="resume"):
        train_from_config(path, resume=True)  # nothing saved yet
    # Record the step count and parameters where each learn() starts and ends.
    calls: list[dict] = []
    learn = PPO.learn

    def params(model):
        return {k: v.clone() for k, v in model.policy.state_dict().items()}

    def spy(self, *args, **kwargs):
        total = kwargs["total_timesteps"] if "total_timesteps" in kwargs else args[0]
        call = {"start": (self.num_timesteps, params(self)), "asked": total}
        out = learn(self, *args, **kwargs)
        call["end"] = (self.num_timesteps, params(self))
        calls.append(call)
        return out

    monkeypatch.setattr(PPO, "learn", spy)
    saved = PPO.load(train_from_config(path), device="cpu")
    first_steps, first_params = calls[0]["end"]
    assert first_steps == saved.num_timesteps == 128
    for key, value in saved.policy.state_dict().items():
        assert (first_params[key] == value).all(), key
    # Resume asking for 256 steps in all.
    path.write_text(yaml.safe_dump({**cfg, "total_timesteps": 256}))
    resumed = PPO.load(train_from_config(path, resume=True), device="cpu")
    assert len(calls) == 2
    start_steps, start_params = calls[1]["start"]
    # It started from the saved model: its step count and every parameter ...
    assert start_steps == 128
    assert start_params.keys() == first_params.keys()
    for key, value in first_params.items():
        assert (start_params[key] == value).all(), key
    # ... and went on from there: the counter continued from 128 (not reset to 0) by the
    # steps asked, in whole rollouts of 2 x 64, and the policy moved.
    end_steps = calls[1]["end"][0]
    rollouts = -(-calls[1]["asked"] // 128)
    assert rollouts >= 1 and end_steps == 128 + 128 * rollouts == resumed.num_timesteps
    assert resumed.num_timesteps >= 256
    moved = resumed.policy.state_dict()
    assert any(not (moved[k] == v).all() for k, v in first_params.items())


def test_bad_train_config_names_the_field(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"algorithm": "PPO", "n_envz": 2}))
    with pytest.raises(ValueError, match="n_envz"):
        load_train_config(path)


def test_single_env_passes_sb3_checker():
    import gymnasium as gym

    check_env(gym.make("multilift/ACTS-v1").unwrapped, warn=False)


def test_bench_evaluates_a_trained_policy_on_the_baseline_path(tmp_path):
    from multilift.evaluation.runner import run_benchmark

    # Trained at the velocity level with ideal thrust: the baseline (backstepping) flies
    # thrust vectors with rigid bodies; bench rebuilds the policy's own env from run.json.
    cfg = {
        "env_id": "multilift/ACTS-v1",
        "env_kwargs": {"scenario": "acts/hover", "action_level": "velocity",
                       "fidelity": "ideal_thrust"},
        "algorithm_kwargs": {"n_steps": 64, "batch_size": 64, "n_epochs": 1},
        "total_timesteps": 64, "n_envs": 1, "out_dir": str(tmp_path / "run"),
        "eval_seeds": [1000],
    }
    path = tmp_path / "train.yaml"
    path.write_text(yaml.safe_dump(cfg))
    model_path = train_from_config(path, progress=False)
    doc = run_benchmark(out_dir=tmp_path / "bench", seeds=[4], policy_path=str(model_path),
                        progress=False)
    assert doc["config"]["policy"] == str(model_path)
    assert doc["config"]["policy_record"]["env_kwargs"]["action_level"] == "velocity"
    rows = {r["controller"]: r for r in doc["runs"]}
    assert set(rows) == {"backstepping", "policy:run"}  # side by side, same scenario, seed
    assert {r["scenario"] for r in doc["runs"]} == {"acts/hover"}
    assert {r["seed"] for r in doc["runs"]} == {4}
    # An untrained policy does not hold the load: the metrics show it, they do not crash.
    run = rows["policy:run"]["metrics"]
    assert run["crashed"] or run["rms_position_error_m"] > 0.01
    assert rows["backstepping"]["metrics"]["rms_position_error_m"] < 0.01
    summary = (tmp_path / "bench" / "summary.md").read_text()
    assert "policy:run" in summary and "backstepping" in summary


def _tiny_config(tmp_path, **over):
    cfg = {
        "env_id": "multilift/ACTS-v1",
        "env_kwargs": {"scenario": "acts/hover", "action_level": "velocity",
                       "fidelity": "ideal_thrust"},
        "algorithm_kwargs": {"n_steps": 32, "batch_size": 64, "n_epochs": 1,
                             "policy_kwargs": {"net_arch": [8]}},
        "total_timesteps": 128, "n_envs": 2, "seed": 3, "checkpoint_every": 64,
        "eval_every": 10_000, "eval_seeds": [1000], "out_dir": str(tmp_path / "run"),
        **over,
    }
    path = tmp_path / "train.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_short_training_is_deterministic_for_a_seed(tmp_path):
    from stable_baselines3 import PPO

    states = []
    for name in ("a", "b"):
        folder = tmp_path / name
        folder.mkdir()
        model = PPO.load(train_from_config(_tiny_config(folder), progress=False), device="cpu")
        states.append(model.policy.state_dict())
    for key, value in states[0].items():
        assert (states[1][key] == value).all(), key


def test_kill_then_resume_continues_from_the_last_checkpoint(tmp_path, monkeypatch):
    from stable_baselines3 import PPO

    from multilift.training import callbacks

    path = _tiny_config(tmp_path, total_timesteps=256)
    real = callbacks.TrainingMonitor.checkpoint

    def killed_after_first(self):
        real(self)
        raise KeyboardInterrupt  # as Ctrl-C right after the first checkpoint

    monkeypatch.setattr(callbacks.TrainingMonitor, "checkpoint", killed_after_first)
    with pytest.raises(KeyboardInterrupt):
        train_from_config(path, progress=False)
    ckpt = tmp_path / "run" / "checkpoints" / "latest.zip"
    saved = PPO.load(ckpt, device="cpu").num_timesteps
    assert 64 <= saved < 256 and not (tmp_path / "run" / "model.zip").exists()
    monkeypatch.setattr(callbacks.TrainingMonitor, "checkpoint", real)
    resumed = PPO.load(train_from_config(path, resume=True, progress=False), device="cpu")
    assert resumed.num_timesteps == 256


def test_truncated_checkpoint_is_a_clear_error(tmp_path):
    path = _tiny_config(tmp_path)
    train_from_config(path, progress=False)
    ckpt = tmp_path / "run" / "checkpoints" / "latest.zip"
    ckpt.write_bytes(ckpt.read_bytes()[: ckpt.stat().st_size // 2])
    with pytest.raises(ValueError, match="latest.zip"):
        train_from_config(path, resume=True, progress=False)


@pytest.mark.parametrize("text, match", [
    ("", "empty"), ("{{{", "not valid YAML"), ("- a\n- b\n", "mapping"),
    ("out_dir: x\n", "total_timesteps"),
    ("total_timesteps: 10\nout_dir: x\nalgorithm: DQN\n", "algorithm"),
])
def test_bad_train_configs_say_what_is_wrong(tmp_path, text, match):
    path = tmp_path / "cfg.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        load_train_config(path)
    with pytest.raises(ValueError, match="not found"):
        load_train_config(tmp_path / "missing.yaml")
    with pytest.raises(ValueError, match=r"not found; did you mean .*cfg\.yaml\?"):
        load_train_config(tmp_path / "cgf.yaml")


def test_algorithm_kwargs_pass_through_without_conflicts(tmp_path):
    from stable_baselines3 import PPO

    path = _tiny_config(tmp_path, algorithm_kwargs={
        "n_steps": 32, "batch_size": 64, "verbose": 1, "device": "cpu", "seed": 5,
        "policy_kwargs": {"net_arch": [8]}})
    model = PPO.load(train_from_config(path, progress=False), device="cpu")
    assert model.verbose == 1 and model.seed == 5
