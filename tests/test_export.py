"""``multilift export``: every committed policy as ONNX, and onnxruntime's actions = SB3's.

The observations are recorded from a short rollout of each policy (deterministic, in the
env its run record rebuilds, residual wrapper and per-agent rows included); onnxruntime
must give stable-baselines3's ``predict(obs, deterministic=True)`` on them within 1e-5.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

ort = pytest.importorskip("onnxruntime")
pytest.importorskip("onnx")
pytest.importorskip("onnxscript")
pytest.importorskip("stable_baselines3")

from multilift.cli import main  # noqa: E402
from multilift.envs.core.system_spec import current_id  # noqa: E402
from multilift.evaluation.export import INPUT, export_onnx, sb3_model  # noqa: E402
from multilift.evaluation.policies import load_policy_run  # noqa: E402

pytestmark = pytest.mark.integration

POLICIES = Path(__file__).resolve().parents[1] / "training" / "policies"
RUNS = sorted(p.name for p in POLICIES.iterdir() if (p / "run.json").is_file())
#: Policy steps recorded per policy.
STEPS = 40


def recorded_observations(run_name: str) -> np.ndarray:
    """Observations (rows for a shared policy) of a deterministic rollout, stacked."""
    run = load_policy_run(POLICIES / run_name)
    env = run.make_env()
    obs, _ = env.reset(seed=2000)
    seen = []
    for _ in range(STEPS):
        seen.append(np.atleast_2d(np.asarray(obs, dtype=np.float32)))
        action, _ = run.policy.predict(obs, deterministic=True)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return np.concatenate(seen)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """run name -> (ONNX file, its export record), each policy exported once."""
    folder = tmp_path_factory.mktemp("onnx")
    return {name: export_onnx(POLICIES / name, folder / f"{name}.onnx") for name in RUNS}


def test_the_committed_policies_are_found():
    assert len(RUNS) >= 6, RUNS


@pytest.mark.parametrize("run_name", RUNS)
def test_onnxruntime_reproduces_sb3_deterministic_actions(run_name, exported):
    done = exported[run_name]
    model = sb3_model(load_policy_run(POLICIES / run_name))
    obs = recorded_observations(run_name)
    expected, _ = model.predict(obs, deterministic=True)
    session = ort.InferenceSession(str(done.path), providers=["CPUExecutionProvider"])
    # A centralized critic's state columns are not the per-agent policy's inputs.
    actions = session.run(None, {INPUT: obs[:, :done.input_size]})[0]
    assert actions.shape == expected.shape == (len(obs), done.output_size)
    np.testing.assert_allclose(actions, expected, rtol=0, atol=1e-5)
    # The recorded actions are not all one action (the comparison would then be weak).
    assert np.ptp(expected, axis=0).max() > 1e-3


@pytest.mark.parametrize("run_name", RUNS)
def test_metadata_names_the_env_and_a_residual_runs_baseline(run_name, exported):
    import onnx

    record = json.loads((POLICIES / run_name / "run.json").read_text())
    meta = {p.key: p.value for p in onnx.load(str(exported[run_name].path)).metadata_props}
    assert meta == exported[run_name].metadata
    assert meta["multilift.env_id"] == current_id(record["env_id"])  # the id it flies on
    assert json.loads(meta["multilift.env_kwargs"]) == record["env_kwargs"]
    assert json.loads(meta["multilift.residual"]) == record["residual"]
    if record["residual"]:
        assert repr(record["residual"]["controller"]) in meta["multilift.baseline"]
        assert f"every {record['residual']['policy_repeat']} periods" in meta["multilift.baseline"]
    else:
        assert "multilift.baseline" not in meta


def test_a_shared_policy_exports_per_agent_on_its_local_observation(exported):
    shared = [n for n in RUNS if json.loads((POLICIES / n / "run.json").read_text())
              .get("multi_agent")]
    assert shared, "no committed multi-agent run"
    for name in shared:
        run = load_policy_run(POLICIES / name)
        model, done = sb3_model(run), exported[name]
        env = run.make_env()
        rows, _ = env.reset(seed=0)
        env.close()
        # One row per quadrotor in; one quadrotor's action out, n of them the team's.
        assert done.output_size == env.agent_action_space.shape[0]
        assert done.output_size * rows.shape[0] == env.action_space.shape[0]
        # The committed one has a centralized critic: its state columns are not inputs.
        assert done.input_size == model.policy.actor_columns < rows.shape[1]


def test_cli_export_prints_the_baseline_of_a_residual_run(tmp_path, capsys):
    out = tmp_path / "policy.onnx"
    assert main(["export", str(POLICIES / "acts-residual-ppo"), "--onnx", str(out)]) == 0
    printed = capsys.readouterr().out
    assert out.is_file() and str(out) in printed
    assert "needs the baseline" in printed and "'backstepping'" in printed


def test_an_rllib_run_is_refused_before_it_is_loaded(tmp_path):
    (tmp_path / "run.json").write_text(json.dumps(
        {"env_id": "multilift/ACTS-v1", "env_kwargs": {}, "residual": None,
         "backend": "rllib"}))
    with pytest.raises(ValueError, match="an RLlib run"):
        export_onnx(tmp_path, tmp_path / "x.onnx")
    assert not (tmp_path / "x.onnx").exists()


def test_cli_export_refuses_a_folder_without_a_run(tmp_path, capsys):
    assert main(["export", str(tmp_path), "--onnx", str(tmp_path / "x.onnx")]) == 2
    assert "run.json" in capsys.readouterr().err
    assert not (tmp_path / "x.onnx").exists()
