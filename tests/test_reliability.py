"""Reliability at the edges: every bad input a clear error naming its field, before
anything runs; benches that never lose or overwrite good results, and resume.

The CLI tests call :func:`multilift.cli.main` (as ``multilift`` does) and check the one
line it prints and its exit code; the Ctrl-C test runs the real command in a subprocess.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import multilift
from multilift.cli import main
from multilift.configs.schema import home_positions, load_system_config
from multilift.evaluation import episodes, runner

ACTS, FLYCRANE = "multilift/ACTS-v1", "multilift/FlyCrane-v1"
ROOT = Path(multilift.__file__).parent


def make(env_id: str = ACTS, **kwargs):
    return gym.make(env_id, compute_capacity_margin=False, **kwargs)


# ---------------------------------------------------------------------------- env kwargs
@pytest.mark.parametrize(("kwargs", "field"), [
    ({"payload_mass": "1"}, "payload_mass"),
    ({"payload_mass": True}, "payload_mass"),
    ({"control_rate_hz": "50"}, "control_rate_hz"),
    ({"control_rate_hz": float("inf")}, "control_rate_hz"),
    ({"cable_length": float("inf")}, "cable_length"),
    ({"cable_length": "1.0"}, "cable_length"),
    ({"compute_capacity_margin": "no"}, "compute_capacity_margin"),
    ({"compute_capacity_margin": 0}, "compute_capacity_margin"),
    ({"action_scale": "1"}, "action_scale"),
    ({"integral_time_constant_s": True}, "integral_time_constant_s"),
    ({"fidelity": 1}, "fidelity"),
    ({"action_level": 3}, "action_level"),
    ({"render_size": (480.0, 640)}, "render_size"),
    ({"render_size": (0, 640)}, "render_size"),
    ({"render_size": (4800, 6400)}, "render_size"),
    ({"render_size": "480x640"}, "render_size"),
    ({"render_size": (True, 640)}, "render_size"),
    ({"reward_weights": {"alive": "1"}}, "reward_weights"),
    ({"reward_widths": {"position_m": float("nan")}}, "reward_widths"),
])
def test_env_kwargs_have_strict_types(kwargs, field) -> None:
    with pytest.raises((TypeError, ValueError), match=field):
        make(**kwargs)


def test_render_mode_of_the_wrong_type() -> None:
    from multilift.envs.systems.acts import ACTSEnv  # gym.make itself fails on a non-string

    with pytest.raises(ValueError, match="render_mode"):
        ACTSEnv(render_mode=1)


def test_flycrane_kwargs_and_vector_env_have_strict_types() -> None:
    with pytest.raises(TypeError, match="compute_hinf"):
        make(FLYCRANE, compute_hinf="yes")
    with pytest.raises(ValueError, match="num_envs"):
        gym.make_vec(ACTS, num_envs="4", vectorization_mode="vector_entry_point")
    with pytest.raises((TypeError, ValueError), match="payload_mass"):
        gym.make_vec(ACTS, num_envs=2, vectorization_mode="vector_entry_point",
                     payload_mass="1")


def test_good_kwargs_still_work() -> None:
    env = make(payload_mass=1, control_rate_hz=50, cable_length=np.float64(1.2),
               render_size=(240, 320), action_scale=0.5, integral_time_constant_s=2)
    obs, _ = env.reset(seed=0)
    assert env.unwrapped.config.load.mass == 1.0 and env.unwrapped.dt == pytest.approx(0.02)
    assert np.all(np.isfinite(obs))


# ---------------------------------------------------------------------------- configs
def acts_cables(length: float) -> list[dict]:
    return [{"quadrotor": i, "length": length} for i in range(3)]


@pytest.mark.parametrize(("system", "config", "field"), [
    ("acts", {"load": {"mass": "1"}}, r"load.*mass must be a number"),
    ("acts", {"load": {"mass": True}}, r"load.*mass must be a number"),
    ("acts", {"quadrotor": {"mass": float("inf")}}, r"quadrotor\.mass.*finite"),
    ("acts", {"load": {"mass": 5000.0}}, r"load\.mass.*less than or equal to 1000"),
    ("acts", {"quadrotor": {"mass": 500.0}}, r"quadrotor\.mass.*less than or equal to 100"),
    ("acts", {"cables": acts_cables(0.01)}, r"cables\.0\.length.*greater than or equal to 0.05"),
    ("acts", {"cables": acts_cables(50.0)}, r"cables\.0\.length.*less than or equal to 20"),
    ("acts", {"home": {"load_position": [0, 0, "1"]}}, r"load_position \[2\] must be a number"),
    ("acts", {"physics": {"gravity": float("nan")}}, r"physics\.gravity.*finite"),
])
def test_config_types_and_plausible_values(system, config, field) -> None:
    with pytest.raises(ValueError, match=field):
        load_system_config(system, config)


@pytest.mark.parametrize(("system", "kwargs", "message"), [
    # Cables too short: the quadrotors touch at the start.
    ("acts", {"config": {"cables": acts_cables(0.3)}}, r"quadrotors 0 and 1 are 0\.33\d* m apart"),
    ("acts", {"cable_length": 0.3}, r"cable_length.*quadrotors 0 and 1 .* apart, less than 2 x "
                                    r"quadrotor\.radius"),
    # Two cables from the one anchor of a point mass in the same direction.
    ("acts", {"config": {"home": {"cable_angles_deg": [[0, 40], [0, 40], [240, 40]]}}},
     r"cables\[0\] and cables\[1\] .*coincident attachment directions"),
    ("acts", {"config": {"home": {"cable_angles_deg": [[0, 0], [120, 0], [240, 40]]}}},
     r"coincident attachment directions"),
    # A quadrotor below the ground.
    ("acts", {"config": {"home": {"cable_angles_deg": [[0, 40], [120, 140], [240, 40]]}}},
     r"quadrotor 1 is at z = .* below the ground"),
    # The load on the ground.
    ("acts", {"config": {"home": {"load_position": [0, 0, 0.04]}}}, r"load reaches z"),
    # Fly-Crane: cables that cannot reach across their anchors (0.7 m apart).
    ("flycrane", {"cable_length": 0.3}, r"cables\[0\], cables\[1\] \(quadrotor 0\).*cannot meet"),
    # Fly-Crane: a cable length that puts the team in contact at the start.
    ("flycrane", {"cable_length": 0.36}, r"quadrotors 0 and 1 are 0\.47\d* m apart"),
    ("flycrane", {"config": {"home": {"alpha_deg": [90, 90, 90]}}}, r"quadrotors 0 and 1"),
])
def test_geometry_that_cannot_fly_is_refused(system, kwargs, message) -> None:
    with pytest.raises(ValueError, match=message):
        make(ACTS if system == "acts" else FLYCRANE, **kwargs)


def test_positions_home_whose_cable_cannot_span_the_distance() -> None:
    from multilift.configs.schema import SystemConfig

    data = load_system_config("acts").model_dump()
    data["home"] = {"kind": "positions", "load_position": [0, 0, 1],
                    "quad_positions": [[2, 0, 2], [-1, 0.5, 1.8], [-1, -0.5, 1.8]]}
    with pytest.raises(ValueError, match=r"cables\[0\] \(length 1 m\) cannot span the 2\.2"):
        load_system_config("acts", SystemConfig.model_construct(**data))


@pytest.mark.parametrize("env_id", [ACTS, FLYCRANE])
def test_the_geometry_check_places_the_team_where_the_env_does(env_id) -> None:
    """The schema's home positions are the env's start (so the check checks the start)."""
    env = make(env_id, cable_length=1.5)
    u = env.unwrapped
    quads, load_pos, rot = home_positions(u.config)
    q, p, quat = u._positions_from_coordinates(u.home, u.config)
    np.testing.assert_allclose(quads, q, atol=1e-12)
    np.testing.assert_allclose(load_pos, p, atol=1e-12)
    import mujoco

    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, quat)
    np.testing.assert_allclose(rot, mat.reshape(3, 3), atol=1e-12)


@pytest.mark.parametrize(("env_id", "length"), [(ACTS, 0.5), (ACTS, 6.0), (FLYCRANE, 0.4),
                                                (FLYCRANE, 6.0)])
def test_accepted_geometry_flies_past_the_first_step(env_id, length) -> None:
    env = make(env_id, cable_length=length)
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(np.zeros(env.action_space.shape))
    assert not terminated, info["termination"]


def test_config_files_missing_or_unparsable(tmp_path) -> None:
    with pytest.raises(ValueError, match=r"config file .*nope\.yaml"):
        make(config=str(tmp_path / "nope.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: acts\ncables: [1,\n")
    with pytest.raises(ValueError, match=r"bad\.yaml is not valid YAML at line"):
        make(config=str(bad))


# ---------------------------------------------------------------------------- CLI
def cli(capsys, *argv: str) -> tuple[int, str]:
    """Run ``multilift argv``: exit code and stderr (argparse's exits included)."""
    try:
        code = main(list(argv))
    except SystemExit as stop:
        code = int(stop.code or 0)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err


@pytest.mark.parametrize("mass", ["inf", "-1", "nan", "0", "heavy", "1e9"])
def test_cli_wrench_mass(capsys, mass) -> None:
    code, err = cli(capsys, "wrench", "acts", "--mass", mass)
    assert code == 2 and "--mass" in err and "kg" in err


def test_cli_out_is_a_file_or_unwritable(capsys, tmp_path) -> None:
    afile = tmp_path / "afile"
    afile.write_text("keep")
    code, err = cli(capsys, "wrench", "acts", "--mass", "1", "--plot", "--out", str(afile))
    assert code == 2 and "--out" in err and "is a file" in err
    bench = ["bench", "--systems", "acts", "--controllers", "backstepping", "--scenarios",
             "acts/hover", "--seeds", "1"]
    code, err = cli(capsys, *bench, "--out", str(afile))
    assert code == 2 and "--out" in err and "is a file" in err and len(err.splitlines()) == 1
    assert afile.read_text() == "keep"
    # /proc exists and is a folder, but no one can write there (root included).
    code, err = cli(capsys, *bench, "--out", "/proc")
    assert code == 2 and "--out '/proc' cannot be created or written" in err
    code, err = cli(capsys, *bench, "--out", "/proc/multilift-results")
    assert code == 2 and "--out" in err


def test_cli_policy_missing_or_corrupt(capsys, tmp_path) -> None:
    code, err = cli(capsys, "bench", "--policy", "missing")
    assert code == 2 and "--policy 'missing'" in err and ".zip.zip" not in err
    run = tmp_path / "run"
    run.mkdir()
    code, err = cli(capsys, "bench", "--policy", str(run))
    assert code == 2 and "no run.json" in err
    (run / "model.zip").write_bytes(b"not a zip")
    code, err = cli(capsys, "bench", "--policy", str(run))
    assert code == 2 and "run.json" in err
    (run / "run.json").write_text(json.dumps({"env_id": ACTS, "env_kwargs": {},
                                              "residual": None, "algorithm": "PPO"}))
    pytest.importorskip("stable_baselines3")
    code, err = cli(capsys, "bench", "--policy", str(run / "model.zip"))
    assert code == 2 and "could not load a policy" in err and len(err.splitlines()) == 1


def test_cli_train_config_missing_empty_unparsable_invalid(capsys, tmp_path) -> None:
    code, err = cli(capsys, "train", str(tmp_path / "missing.yaml"))
    assert code == 2 and "missing.yaml" in err and "not found" in err
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    code, err = cli(capsys, "train", str(empty))
    assert code == 2 and "is empty" in err and "total_timesteps" in err
    bad = tmp_path / "bad.yaml"
    bad.write_text("total_timesteps: [1,\n")
    code, err = cli(capsys, "train", str(bad))
    assert code == 2 and "not valid YAML at line" in err and len(err.splitlines()) == 1
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text(f"total_timesteps: abc\nout_dir: {tmp_path / 'o'}\n")
    code, err = cli(capsys, "train", str(wrong))
    assert code == 2 and "total_timesteps" in err


def test_cli_unknown_names_list_the_known_ones(capsys) -> None:
    code, err = cli(capsys, "bench", "--controllers", "backsteping")
    assert code == 2 and "unknown controller 'backsteping'" in err and "backstepping" in err
    code, err = cli(capsys, "bench", "--systems", "act")
    assert code == 2 and "unknown system 'act'" in err and "acts" in err
    code, err = cli(capsys, "bench", "--scenarios", "acts/hovr")
    assert code == 2 and "unknown scenario 'acts/hovr'" in err and "acts/hover" in err


def test_cli_ctrl_c_exits_130_without_a_traceback(tmp_path) -> None:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT.parent)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    proc = subprocess.Popen(
        [sys.executable, "-m", "multilift.cli", "bench", "--systems", "acts", "--controllers",
         "backstepping", "--scenarios", "acts/hover", "--seeds", "50", "--out",
         str(tmp_path / "out")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, cwd=tmp_path,
        # A shell's background job inherits SIGINT ignored, and Python then never raises
        # KeyboardInterrupt: give the child the default disposition, as a terminal would.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        journal = tmp_path / "out" / "runs.jsonl"
        while time.monotonic() < deadline and proc.poll() is None:  # wait for a run to finish
            if journal.is_file() and journal.read_text().count("\n") >= 1:
                break
            time.sleep(0.2)
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    text = err.decode()
    assert proc.returncode == 130, text
    assert "Traceback" not in text and "multilift: interrupted" in text
    assert not (tmp_path / "out" / "results.json").exists()


def test_ctrl_c_that_numba_turns_into_an_error_reads_as_an_interruption(monkeypatch, capsys):
    """A Ctrl-C during a compile reaches the CLI as numba's own error: exit 130 all the same."""
    from multilift import cli

    monkeypatch.setattr(cli, "_cmd_list", lambda args: (_ for _ in ()).throw(
        RuntimeError("no compiled object yet for <Library 'read_state'>")))
    assert cli.main(["list"]) == 2  # without a Ctrl-C it is an error
    try:
        with pytest.raises(KeyboardInterrupt):  # the handler notes it, then raises as usual
            cli._note_sigint(signal.SIGINT, None)
        assert cli.main(["list"]) == 130
    finally:
        cli._SIGINT_SEEN[0] = False
    assert "multilift: interrupted (numba was compiling" in capsys.readouterr().err


# ---------------------------------------------------------------------------- bench
BENCH = {"systems": ["acts"], "controllers": ["backstepping"], "scenarios": ["acts/hover"],
         "progress": False}


def outputs(folder: Path) -> dict[str, bytes]:
    return {name: (folder / name).read_bytes()
            for name in ("results.json", "results.csv", "summary.md")}


def runs_of(folder: Path) -> list[dict]:
    return json.loads((folder / "results.json").read_text())["runs"]


def counting_run_episode(monkeypatch, fail_on: int | None = None,
                         error: type[BaseException] = KeyboardInterrupt) -> list[tuple]:
    """Count real episodes; raise ``error`` when episode number ``fail_on`` starts."""
    real, calls = episodes.run_episode, []

    def run(system, controller, scenario, seed, *args, **kwargs):
        calls.append((system, controller, scenario, seed))
        if fail_on is not None and len(calls) == fail_on:
            raise error("stopped mid-run")
        return real(system, controller, scenario, seed, *args, **kwargs)

    monkeypatch.setattr(episodes, "run_episode", run)
    return calls


def test_failed_or_empty_bench_leaves_the_results_untouched(tmp_path, monkeypatch) -> None:
    out = tmp_path / "out"
    runner.run_benchmark(out_dir=out, seeds=2, **BENCH)
    before = outputs(out)
    assert len(runs_of(out)) == 2
    with monkeypatch.context() as patch:  # a run that fails half-way
        counting_run_episode(patch, fail_on=2, error=RuntimeError)
        with pytest.raises(RuntimeError, match="stopped mid-run"):
            runner.run_benchmark(out_dir=out, seeds=3, **BENCH)
    assert outputs(out) == before
    with monkeypatch.context() as patch:  # an interrupted one
        counting_run_episode(patch, fail_on=1)
        with pytest.raises(KeyboardInterrupt):
            runner.run_benchmark(out_dir=out, seeds=3, **BENCH)
    assert outputs(out) == before
    for bad in ({"controllers": ["nope"]}, {"systems": ["flycrane"]},  # nothing to run
                {"controllers": ["robust-kinematic"]}):
        with pytest.raises(ValueError):
            runner.run_benchmark(out_dir=out, seeds=3, **{**BENCH, **bad})
    assert outputs(out) == before
    assert not list(out.glob("*.partial"))


def test_resume_finishes_an_interrupted_bench_with_the_same_numbers(tmp_path,
                                                                    monkeypatch) -> None:
    whole = tmp_path / "whole"
    runner.run_benchmark(out_dir=whole, seeds=4, **BENCH)
    out = tmp_path / "resumed"
    calls = counting_run_episode(monkeypatch, fail_on=3)  # seeds 0, 1 finish; 2 is cut
    with pytest.raises(KeyboardInterrupt):
        runner.run_benchmark(out_dir=out, seeds=4, **BENCH)
    journal = (out / "runs.jsonl").read_text().splitlines()
    assert [json.loads(line)["key"][3] for line in journal] == [0, 1]
    assert not (out / "results.json").exists()
    # A write cut off mid-line, and a line whose time series was lost: neither counts.
    lost = json.loads(journal[1])
    (out / "runs" / lost["series"]).unlink()
    with open(out / "runs.jsonl", "a") as fh:
        fh.write('{"key": ["acts", "backstepping", "acts/hover", 3], "row": {"sys')
    monkeypatch.undo()
    calls = counting_run_episode(monkeypatch)  # no failure now
    runner.run_benchmark(out_dir=out, seeds=4, resume=True, **BENCH)
    seeds = [c[3] for c in calls]
    assert seeds == [1, 2, 3]  # seed 0 reused; 1 (series lost), 2 (cut off), 3 flown
    assert runs_of(out) == runs_of(whole)
    assert (out / "results.csv").read_bytes() == (whole / "results.csv").read_bytes()
    assert (out / "summary.md").read_bytes() == (whole / "summary.md").read_bytes()
    # Resuming a finished bench flies nothing and writes the same results.
    calls.clear()
    runner.run_benchmark(out_dir=out, seeds=4, resume=True, **BENCH)
    assert calls == [] and runs_of(out) == runs_of(whole)
    # Without resume the bench starts over.
    runner.run_benchmark(out_dir=out, seeds=1, **BENCH)
    assert [c[3] for c in calls] == [0] and len(runs_of(out)) == 1


def test_cli_bench_resume_flag(capsys, tmp_path, monkeypatch) -> None:
    out = tmp_path / "out"
    seen = {}

    def fake(**kwargs):
        seen.update(kwargs)
        (out / "summary.md").parent.mkdir(parents=True, exist_ok=True)
        (out / "summary.md").write_text("# table\n")
        return {"runs": []}

    monkeypatch.setattr(runner, "run_benchmark", fake)
    assert main(["bench", "--resume", "--out", str(out)]) == 0
    assert seen["resume"] is True
    assert main(["bench", "--out", str(out)]) == 0
    assert seen["resume"] is False
    capsys.readouterr()
