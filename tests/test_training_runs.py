"""Training runs: fresh folders, overrides, benchable checkpoints, Ctrl-C, bare SB3 models."""

import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

pytest.importorskip("stable_baselines3")

from multilift.cli import build_parser, main  # noqa: E402
from multilift.evaluation.policies import load_policy_run  # noqa: E402
from multilift.training.run_record import RunOptions  # noqa: E402
from multilift.training.sb3 import train_from_config  # noqa: E402

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[1]
ENV_KWARGS = {"scenario": "acts/hover", "action_level": "velocity", "fidelity": "ideal_thrust"}


def tiny_config(folder: Path, **over) -> Path:
    """A config of a few hundred steps, 2 copies, checkpoints every 64 steps, no out_dir."""
    cfg = {"env_id": "multilift/ACTS-v1", "env_kwargs": ENV_KWARGS,
           "algorithm_kwargs": {"n_steps": 32, "batch_size": 64, "n_epochs": 1,
                                "policy_kwargs": {"net_arch": [8]}},
           "total_timesteps": 128, "n_envs": 2, "seed": 3, "checkpoint_every": 64,
           "eval_every": 1_000_000, "eval_seeds": [1000], **over}
    path = folder / "tiny.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def record(run: Path) -> dict:
    return json.loads((run / "run.json").read_text())


def test_each_run_gets_a_fresh_folder_and_records_the_overrides(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tiny_config(tmp_path)
    assert main(["train", str(path), "--seed", "7", "--total-timesteps", "64"]) == 0
    train_from_config(path, progress=False)
    runs = sorted((tmp_path / "runs").iterdir())
    assert len(runs) == 2 and all(r.name.startswith("tiny-") for r in runs)
    first, second = (record(r) for r in runs)
    assert first["status"] == second["status"] == "completed"
    assert first["overrides"] == {"seed": 7, "total_timesteps": 64}
    assert first["config"]["seed"] == 7 and first["config"]["total_timesteps"] == 64
    assert first["trained_timesteps"] == 64 and second["trained_timesteps"] == 128
    assert second["overrides"] == {} and second["config"]["seed"] == 3
    assert first["config"]["out_dir"] != second["config"]["out_dir"]


def test_a_folder_holding_a_run_is_refused_and_resume_continues_it(tmp_path):
    path = tiny_config(tmp_path)
    run = tmp_path / "run"
    train_from_config(path, progress=False, options=RunOptions(out=str(run)))
    curve = (run / "eval.csv").read_text()
    with pytest.raises(ValueError, match="not empty") as err:
        train_from_config(path, progress=False, options=RunOptions(out=str(run)))
    assert str(run) in str(err.value) and "--resume" in str(err.value) \
        and "--out" in str(err.value)
    assert (run / "eval.csv").read_text() == curve  # nothing was touched
    options = RunOptions(out=str(run), total_timesteps=256)
    train_from_config(path, resume=True, progress=False, options=options)
    rec = record(run)
    assert rec["status"] == "completed" and rec["trained_timesteps"] == 256
    assert rec["overrides"] == {"total_timesteps": 256, "out": str(run)}
    steps = [row.split(",")[0] for row in (run / "eval.csv").read_text().splitlines()[1:]]
    assert steps == ["128", "256"]  # one curve, no step evaluated twice
    assert load_policy_run(run).trained_timesteps == 256


def test_run_is_benchable_mid_run_and_at_each_checkpoint(tmp_path, monkeypatch):
    from multilift.training import callbacks

    path = tiny_config(tmp_path, total_timesteps=192)
    run = tmp_path / "run"
    real = callbacks.TrainingMonitor.checkpoint
    seen = []

    def bench_while_training(self):
        real(self)
        loaded = load_policy_run(run)  # the run is in flight: no model.zip yet
        seen.append((record(run)["status"], Path(loaded.model_file).name,
                     loaded.trained_timesteps))

    monkeypatch.setattr(callbacks.TrainingMonitor, "checkpoint", bench_while_training)
    train_from_config(path, progress=False, options=RunOptions(out=str(run)))
    assert seen[0] == ("in_progress", "model_64_steps.zip", 64)
    assert seen[1] == ("in_progress", "model_128_steps.zip", 128)
    done = load_policy_run(run)
    assert Path(done.model_file).name == "model.zip" and done.trained_timesteps == 192
    chosen = load_policy_run(run, checkpoint=128)
    assert Path(chosen.model_file).name == "model_128_steps.zip"
    assert chosen.trained_timesteps == 128 and chosen.name == "policy:run"
    with pytest.raises(ValueError, match="64, 128, 192"):
        load_policy_run(run, checkpoint=100)
    inside = load_policy_run(run / "checkpoints" / "latest.zip")  # finds the run's run.json
    assert inside.env_kwargs == ENV_KWARGS and inside.trained_timesteps == 192


def test_bench_cli_says_which_checkpoint_it_flew(tmp_path, capsys):
    path = tiny_config(tmp_path)
    run = tmp_path / "run"
    train_from_config(path, progress=False, options=RunOptions(out=str(run)))
    capsys.readouterr()
    out = tmp_path / "bench"
    assert main(["bench", "--policy", str(run), "--checkpoint", "64", "--seeds", "1",
                 "--controllers", "backstepping", "--out", str(out)]) == 0
    flown = run / "checkpoints" / "model_64_steps.zip"
    assert f"policy flown: {flown} (64 training steps)" in capsys.readouterr().out
    doc = json.loads((out / "results.json").read_text())
    assert doc["config"]["policy_record"]["model_file"] == str(flown)
    assert doc["config"]["policy_record"]["trained_timesteps"] == 64
    assert {r["controller"] for r in doc["runs"]} == {"backstepping", "policy:run"}
    assert main(["bench", "--policy", str(run), "--checkpoint", "65", "--out", str(out)]) == 2
    assert "64, 128" in capsys.readouterr().err


def test_an_sb3_model_without_run_json_is_benched_on_an_env_id(tmp_path, capsys):
    import gymnasium as gym
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", gym.make("multilift/ACTS-v1", **ENV_KWARGS), n_steps=32,
                batch_size=32, policy_kwargs={"net_arch": [8]}, device="cpu")
    mine = tmp_path / "mine.zip"
    model.save(mine)
    out = tmp_path / "bench"
    args = ["bench", "--policy", str(mine), "--seeds", "1", "--controllers", "backstepping",
            "--out", str(out), "--env-id", "multilift/ACTS-v1"]
    assert main([*args, "--env-kwargs", json.dumps(ENV_KWARGS)]) == 0
    doc = json.loads((out / "results.json").read_text())
    assert {r["controller"] for r in doc["runs"]} == {"backstepping", "policy:mine"}
    assert doc["config"]["policy_record"]["env_kwargs"] == ENV_KWARGS
    assert doc["config"]["policy_record"]["model_file"] == str(mine)
    capsys.readouterr()
    for extra, message in ((["--env-kwargs", "{scenario"], "not valid JSON"),
                           (["--env-kwargs", "[1, 2]"], "JSON object"),
                           (["--env-kwargs", '{"scenario": "acts/hover"}'], "space"),
                           (["--env-kwargs", '{"scenaro": "acts/hover"}'], "scenaro")):
        assert main([*args, *extra]) == 2
        assert message in capsys.readouterr().err
    assert main([*args[:-1], "multilift/ACTS-v9"]) == 2
    err = capsys.readouterr().err
    assert "'multilift/ACTS-v9' is not a multilift system id" in err and "ACTS-v1" in err
    assert main(args[:-2]) == 2  # no run.json and no --env-id: how to give one
    assert "--env-id" in capsys.readouterr().err


def test_a_run_record_missing_required_keys_is_refused_naming_them(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "model.zip").write_bytes(b"unused")
    (run / "run.json").write_text(json.dumps({"schema": 1, "env_id": "multilift/ACTS-v1"}))
    with pytest.raises(ValueError, match="required keys env_kwargs, residual"):
        load_policy_run(run)


def test_committed_policies_load_as_before(tmp_path):
    for run in sorted((ROOT / "training" / "policies").iterdir()):
        rec = record(run)
        loaded = load_policy_run(run)
        assert loaded.model_file == str(run / "model.zip")
        assert loaded.trained_timesteps == rec["trained_timesteps"]
        assert loaded.name == f"policy:{run.name}"


def test_into_policies_writes_only_the_committed_folder_and_refuses_it_full(tmp_path):
    shipped = ROOT / "configs" / "train" / "acts_hover.yaml"
    assert "out_dir" not in yaml.safe_load(shipped.read_text())
    with pytest.raises(ValueError, match="acts-hover-ppo is not empty"):
        train_from_config(shipped, progress=False, options=RunOptions(into_policies=True))
    with pytest.raises(ValueError, match="give one"):
        train_from_config(shipped, options=RunOptions(into_policies=True, out="x"))
    with pytest.raises(ValueError, match="no policy_dir"):
        train_from_config(tiny_config(tmp_path), options=RunOptions(into_policies=True))


def test_ctrl_c_keeps_a_checkpoint_and_prints_the_resume_command(tmp_path):
    path = tiny_config(tmp_path, total_timesteps=10_000_000)
    run = tmp_path / "run"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT.parent)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    proc = subprocess.Popen(
        [sys.executable, "-m", "multilift.cli", "train", str(path), "--out", str(run),
         "--seed", "5"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, cwd=tmp_path,
        # A shell's background job inherits SIGINT ignored: give the child the default
        # disposition, as a terminal would (see test_reliability's Ctrl-C test).
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and proc.poll() is None:  # wait for a checkpoint
            if list((run / "checkpoints").glob("model_*_steps.zip")):
                break
            time.sleep(0.2)
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    text = err.decode()
    assert proc.returncode == 130, text
    assert "Traceback" not in text
    kept = text.split("checkpoint kept: ")[1].split(" ")[0]
    assert Path(kept).is_file() and Path(kept).parent == run / "checkpoints"
    command = text.split("continue with: ")[1].strip()
    words = shlex.split(command)
    assert words[:3] == ["multilift", "train", str(path)]
    args = build_parser().parse_args(words[1:])
    assert args.resume and args.out == str(run) and args.seed == 5
    steps = int(Path(kept).name.split("_")[1])
    assert load_policy_run(run).model_file == kept  # the newest model of the run
    assert load_policy_run(run).trained_timesteps == steps
    assert record(run)["status"] == "in_progress"
