"""`multilift sweep`: training runs (hyperparameters x domain randomisation) on Ray Tune,
on a local Ray of 2 CPUs; a trial's numbers are those of the same run trained here.

Opt-in set ``-m distributed`` (``./run test-distributed``), skipped where Ray is absent.
"""

import csv
import json

import pytest
import yaml

ray = pytest.importorskip("ray")
pytest.importorskip("ray.tune")
pytest.importorskip("stable_baselines3")

from multilift.cli import main  # noqa: E402
from multilift.training.sb3 import train_from_config  # noqa: E402
from multilift.training.sweep import load_sweep, run_sweep, trial_config, trials  # noqa: E402

pytestmark = [pytest.mark.distributed, pytest.mark.integration]

SHORT = {"base": "hover", "task": {"kind": "hover", "duration_s": 0.2}}
RANDOM = {**SHORT, "name": "acts/short-dr",
          "randomization": {"payload_mass_scale": [0.8, 1.2], "thrust_scale": [0.95, 1.05]}}




def _sweep(tmp_path, **over):
    base = {
        "env_id": "multilift/ACTS-v1",
        "env_kwargs": {"scenario": SHORT, "action_level": "velocity", "fidelity": "rigid_body"},
        "algorithm_kwargs": {"n_steps": 16, "batch_size": 32, "n_epochs": 1,
                             "policy_kwargs": {"net_arch": [8]}},
        "total_timesteps": 64, "n_envs": 2, "checkpoint_every": 32, "eval_every": 32,
        "eval_seeds": [1000], "out_dir": "unused",
    }
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    sweep = {"train": "base.yaml",
             "grid": {"algorithm_kwargs.learning_rate": [1e-4, 3e-3],
                      "env_kwargs.scenario": [SHORT, RANDOM]},
             "overrides": {"total_timesteps": 96},
             "out_dir": str(tmp_path / "sweep"), **over}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(sweep))
    return path


def test_sweep_trials_are_the_runs_trained_here(local_ray, tmp_path):
    path = _sweep(tmp_path)
    rows = run_sweep(path, progress=False)
    assert len(rows) == 4
    scores = [r["metrics"]["rms_position_error_m"] for r in rows]
    assert scores == sorted(scores)  # best first
    table = json.loads((tmp_path / "sweep" / "sweep.json").read_text())
    assert len(table["trials"]) == 4
    assert (tmp_path / "sweep" / "sweep.csv").read_text().count("\n") == 5
    # Retrain one trial's config here: the same learning curve, number for number.
    sweep, base = load_sweep(path)
    pick = rows[-1]
    record = json.loads((tmp_path / "sweep" / pick["run"] / "run.json").read_text())
    assert record["trained_timesteps"] == 96
    assert record["env_kwargs"]["scenario"] == pick["changes"]["env_kwargs.scenario"]
    local = trial_config(base, {**sweep.overrides, **pick["changes"]})
    local["out_dir"] = str(tmp_path / "local")
    (tmp_path / "local.yaml").write_text(yaml.safe_dump(local))
    train_from_config(tmp_path / "local.yaml", progress=False)

    def curve(folder):
        with open(folder / "eval.csv", newline="") as fh:
            return [{k: v for k, v in row.items() if k != "wall_time_s"}
                    for row in csv.DictReader(fh)]

    assert curve(tmp_path / "local") == curve(tmp_path / "sweep" / pick["run"])


def test_cli_sweep_resume_keeps_finished_trials(local_ray, tmp_path, capsys):
    path = _sweep(tmp_path, grid={"algorithm_kwargs.learning_rate": [1e-4, 3e-3]})
    assert main(["sweep", str(path)]) == 0
    assert "2 trials" in capsys.readouterr().out
    first = json.loads((tmp_path / "sweep" / "sweep.json").read_text())["trials"]
    assert main(["sweep", "--resume", str(path)]) == 0  # nothing left to run: same table
    assert json.loads((tmp_path / "sweep" / "sweep.json").read_text())["trials"] == first


def test_bad_sweeps_say_what_is_wrong(tmp_path):
    with pytest.raises(ValueError, match="n_envs"):
        load_sweep(_sweep(tmp_path, grid={"n_envs": [2, 0]}))
    with pytest.raises(ValueError, match="not a mapping"):
        load_sweep(_sweep(tmp_path, grid={"n_envs.x": [1]}))
    with pytest.raises(ValueError, match="train config"):
        load_sweep(_sweep(tmp_path, train="nowhere.yaml"))
    with pytest.raises(ValueError, match="metric"):
        load_sweep(_sweep(tmp_path, metric="reward"))
    with pytest.raises(ValueError, match="no sweep to restore"):
        run_sweep(_sweep(tmp_path), resume=True, progress=False)
    assert len(trials(load_sweep(_sweep(tmp_path))[0])) == 4


def test_shipped_sweep_validates_every_trial():
    from importlib import resources

    path = resources.files("multilift.configs").joinpath("sweeps/acts_hover_dr.yaml")
    sweep, _ = load_sweep(str(path))
    assert len(trials(sweep)) == 6


def test_a_restarted_trial_resumes_from_its_checkpoint(tmp_path, monkeypatch):
    """Tune restarts an interrupted trial in its own folder: it continues that run."""
    from ray import tune

    from multilift.training import sweep as sweep_module

    class Context:
        def get_trial_dir(self):
            return str(tmp_path / "trial")

    reported = []
    (tmp_path / "trial").mkdir()
    monkeypatch.setattr(tune, "get_context", Context)
    monkeypatch.setattr(tune, "report", reported.append)
    sweep, base = load_sweep(_sweep(tmp_path))
    keys = list(sweep.grid)
    params = {"p0": 1e-4, "p1": SHORT}
    first = sweep_module.run_trial(params, base, keys, sweep.overrides)
    curve = (tmp_path / "trial" / "run" / "eval.csv").read_text()
    again = sweep_module.run_trial(params, base, keys, sweep.overrides)
    # Resumed at its total: no step more, no evaluation more (a fresh run would append).
    assert (tmp_path / "trial" / "run" / "eval.csv").read_text() == curve
    # NaN (the attitude error of a point-mass load) equals itself here, as in the curve.
    assert json.dumps(again) == json.dumps(first)
    assert [json.dumps(r) for r in reported] == [json.dumps(first)] * 2
