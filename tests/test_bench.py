"""The benchmark runner and the CLI end to end, on a tiny suite."""

import json

import pytest

from multilift.cli import main
from multilift.evaluation.runner import run_benchmark

pytestmark = pytest.mark.integration

SCHEMA_METRICS = {
    "rms_position_error_m", "max_position_error_m", "rms_attitude_error_deg",
    "rms_angle_error_deg", "min_capacity_margin", "time_below_zero_margin_s",
    "thrust_saturation_fraction", "min_tension_n", "slack_events", "effort", "success",
    "crashed", "crash_time_s", "hinf_ratio_max", "wrench_estimation_error",
}


def test_tiny_suite_writes_every_file(tmp_path):
    doc = run_benchmark(out_dir=tmp_path, scenarios=["acts/hover"], seeds=2, progress=False)
    data = json.loads((tmp_path / "results.json").read_text())
    assert data["schema"] == 1 and data == json.loads(json.dumps(doc, default=str))
    assert len(data["runs"]) == 2
    for run in data["runs"]:
        assert {"system", "controller", "scenario", "seed", "metrics"} <= set(run)
        assert SCHEMA_METRICS <= set(run["metrics"])
        assert run["metrics"]["success"] is True
        assert run["metrics"]["rms_position_error_m"] < 0.02
    assert {"suite", "seeds"} <= set(data["config"]) and "mujoco" in data["versions"]
    summary = (tmp_path / "summary.md").read_text()
    assert "backstepping" in summary and "acts/hover" in summary
    assert (tmp_path / "results.csv").read_text().count("\n") == 3
    plots = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert "position_error_histogram_acts.png" in plots
    assert any(p.startswith("tracking_backstepping") for p in plots)


def test_cli_list_wrench_tune(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "multilift/ACTS-v1" in out and "acts/trig-50hz-noise" in out and "backstepping" in out
    assert main(["wrench", "acts", "--mass", "1.15", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert abs(report["theta_at_gamma_zero_deg"] - 71.5) < 1.0
    assert {"sweep", "gamma_max", "theta_at_gamma_max_deg"} <= set(report)
    assert main(["tune", "--json"]) == 0
    tune = json.loads(capsys.readouterr().out)
    assert abs(tune["k_q"] - 0.38) < 0.01 and tune["gamma"] > 0


def test_cli_reports_bad_input(capsys):
    assert main(["bench", "--scenarios", "acts/nope", "--seeds", "1"]) == 2
    assert "acts/nope" in capsys.readouterr().err



def test_video_is_asked_of_the_first_seed_of_each_scenario(tmp_path, monkeypatch):
    from multilift.evaluation import runner

    asked, real = [], runner.fly_job

    def fly_without_frames(job, run, video):
        asked.append((job[3], video))
        return real(job, run, False)

    monkeypatch.setattr(runner, "fly_job", fly_without_frames)
    run_benchmark(out_dir=tmp_path, scenarios=["acts/hover"], controllers=["backstepping"],
                  seeds=[3, 4], video=True, progress=False)
    assert sorted(asked) == [(3, True), (4, False)]
