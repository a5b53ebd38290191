"""The bench's shipped suites, summary.md's units and failure reasons, and the plots' facets."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from multilift.cli import build_parser, main
from multilift.configs.suites import DEFAULT_SUITE, SUITES, load_suite, suite_size
from multilift.evaluation import episodes, runner
from multilift.evaluation.experiments import EXPERIMENTS, experiment_rows
from multilift.evaluation.formation_metrics import FormationRecorder
from multilift.evaluation.metrics import SUCCESS_RMS_POSITION_M, RunRecorder
from multilift.evaluation.plots import runs as run_plots
from multilift.evaluation.summary import summary_markdown

pytestmark = pytest.mark.unit


def triples(suite: dict) -> list[tuple]:
    return runner.plan_runs(suite, None, None, None)


def test_the_quick_suite_is_the_default_and_a_part_of_the_full_one() -> None:
    quick, full = load_suite(), load_suite("full")
    assert DEFAULT_SUITE == "quick" and quick == load_suite("quick") and set(SUITES) >= {
        "quick", "full"}
    assert set(triples(quick)) < set(triples(full))
    # Every system and every baseline of the full suite, with the same seeds.
    assert {t[0] for t in triples(quick)} == {t[0] for t in triples(full)}
    assert {t[1] for t in triples(quick)} == {t[1] for t in triples(full)}
    assert quick["seeds"] == full["seeds"]
    assert suite_size(quick) < suite_size(full) / 2
    # The experiments' rows in the quick suite are rows of the full ladders.
    assert {experiment_rows(e)[0] for e in quick["experiments"]} == set(full["experiments"])
    for entry in quick["experiments"]:
        name, values = experiment_rows(entry)
        assert set(values) <= set(EXPERIMENTS[name][1])


def test_the_full_suite_keeps_every_run_it_had() -> None:
    plan = triples(load_suite("full"))
    assert len(plan) == 74 and len(set(plan)) == 74
    assert sum(s == "cableteam" for s, _, _ in plan) == 15
    # Two controllers on nine scenarios (fov-turn-fixed and singularity added).
    assert sum(s == "formation" for s, _, _ in plan) == 18


def test_a_scenario_dict_is_flown_by_its_systems_baselines() -> None:
    """A dict named by its ``base`` only (a training config's) finds its system's suite."""
    custom = {"base": "flycrane/random-disturbance", "measurement": {"rate_hz": None}}
    plan = runner.plan_runs(load_suite(), None, ["robust-kinematic"], [custom])
    assert plan == [("flycrane", "robust-kinematic", custom)]
    named = {**custom, "name": "flycrane/random-disturbance-state"}
    assert runner.plan_runs(load_suite(), None, ["robust-kinematic"], [named]) == [
        ("flycrane", "robust-kinematic", named)]


def test_unknown_suite_names_the_choices(capsys) -> None:
    with pytest.raises(ValueError, match="'nope' is unknown; choices: quick, full"):
        load_suite("nope")
    with pytest.raises(ValueError, match="choices: quick, full"):
        runner.run_benchmark(suite="nope", progress=False)
    assert main(["bench", "--suite", "nope"]) == 2
    assert "choices: quick, full" in capsys.readouterr().err


def test_cli_passes_the_suite(monkeypatch, tmp_path) -> None:
    seen: list[dict] = []

    def fake_bench(**kwargs):
        seen.append(kwargs)
        (tmp_path / "summary.md").write_text("# fake\n")
        return {"runs": []}

    monkeypatch.setattr(runner, "run_benchmark", fake_bench)
    assert main(["bench", "--out", str(tmp_path)]) == 0
    assert main(["bench", "--suite", "full", "--out", str(tmp_path)]) == 0
    assert [k["suite"] for k in seen] == ["quick", "full"]


def test_bench_help_gives_the_defaults() -> None:
    sub = build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    text = sub["bench"].format_help()
    for name in SUITES:
        size = suite_size(load_suite(name))
        assert f"{name} (configs/" in text and f"{size} runs" in text
    assert "seeds 0..1" in text and "default: quick" in text and "default: results" in text
    assert "(default: 0.055)" in sub["tune"].format_help()


def test_experiment_values_must_be_on_the_ladder() -> None:
    assert experiment_rows("acts/wrench-limit") == ("acts/wrench-limit",
                                                    EXPERIMENTS["acts/wrench-limit"][1])
    assert experiment_rows({"name": "acts/dynamic-limit", "values": [45]})[1] == (45.0,)
    with pytest.raises(ValueError, match="must be some of"):
        experiment_rows({"name": "acts/dynamic-limit", "values": [40]})
    with pytest.raises(ValueError, match="unknown"):
        experiment_rows({"name": "acts/nope"})


def test_interleave_takes_the_systems_in_turn() -> None:
    systems = ["acts", "acts", "acts", "fpr", "formation", "formation"]
    assert runner.interleave_systems(range(6), systems) == [0, 3, 4, 1, 5, 2]
    assert sorted(runner.interleave_systems([1, 2, 5], systems)) == [1, 2, 5]


def result(system: str, controller: str, scenario: str, seed: int, **metrics) -> SimpleNamespace:
    flown = {"env_id": f"multilift/{system}-v0", "fidelity": "rigid_body",
             "action_level": "velocity", "control_rate_hz": 100.0}
    return SimpleNamespace(system=system, controller=controller, scenario=scenario, seed=seed,
                           metrics=metrics, flown=flown)


def test_summary_is_in_mm_and_says_why_runs_failed() -> None:
    runs = [
        result("acts", "backstepping", "acts/hover", 0, rms_position_error_m=0.00123,
               max_position_error_m=0.0032, rms_angle_error_deg=0.17, success=True,
               failure_reason=None),
        result("flycrane", "robust-kinematic", "flycrane/disturbance", 0,
               rms_position_error_m=0.342, success=False,
               failure_reason="RMS load error 342 mm >= 100 mm"),
        result("flycrane", "robust-kinematic", "flycrane/disturbance", 1,
               rms_position_error_m=0.342, success=False,
               failure_reason="RMS load error 342 mm >= 100 mm"),
        result("formation", "bearing-mpc", "formation/obstacle", 0, min_distance_m=0.25,
               success=False, failure_reason="terminated: crash:quad_quad at 3.20 s"),
    ]
    text = summary_markdown(runs, {})
    assert "## ACTS" in text and "## Fly-Crane" in text and "## Bearing formations" in text
    assert "RMS load error (mm)" in text and "| 1.23 | 3.2 | 0.17 |" in text
    assert "| 342 ± 0 |" in text and "| 0/2 | seed 0, 1: RMS load error 342 mm >= 100 mm |" in text
    assert "min distance (mm)" in text and "| 250 |" in text
    assert "seed 0: terminated: crash:quad_quad at 3.20 s" in text
    assert "Flown in `multilift/acts-v0`." in text
    assert "| backstepping | acts/hover | rigid_body, velocity, 100 Hz | 1 |" in text
    assert "| 1/1 | - |" in text
    # A column no run of a system has is left out of that system's table.
    acts = text.split("## Fly-Crane")[0]
    assert "L2 gain" not in acts and "contact force" not in acts


def test_failure_reasons_name_the_criterion() -> None:
    rec = RunRecorder(angle_mask=np.zeros(3, dtype=bool), rigid_load=False)
    assert rec.failure_reason(0.01) is None
    assert rec.failure_reason(0.5) == (
        f"RMS load error 500 mm >= {SUCCESS_RMS_POSITION_M * 1e3:.0f} mm")
    rec.mark_crash(2.5, "crash:load_ground")
    assert rec.failure_reason(0.01) == "terminated: crash:load_ground at 2.50 s"
    form = FormationRecorder(threshold=0.05, safety_distance=0.3, has_fov=True,
                             has_obstacles=False, manoeuvre_start_s=None)
    assert form.failure_reason(2.0, 0.01, 0.5, 0) is None
    why = form.failure_reason(None, 0.2, 0.25, 3)
    assert "never converged" in why and "250 mm apart < 300 mm" in why and "3 periods" in why


@pytest.mark.integration
def test_a_crash_says_its_termination() -> None:
    scenario = {"base": "dynamic-limit", "name": "acts/too-fast",
                "task": {"amplitude": [0.5] + [0.0] * 8, "frequency_hz": [0.8] + [0.0] * 8}}
    m = episodes.run_episode("acts", "backstepping", scenario, 0).metrics
    assert m["crashed"] and not m["success"] and m["crash_reason"]
    assert m["failure_reason"] == f"terminated: {m['crash_reason']} at {m['crash_time_s']:.2f} s"


def test_plots_facet_with_few_series_per_axis(monkeypatch, tmp_path) -> None:
    figures = []
    monkeypatch.setattr(run_plots, "_save", lambda fig, path: figures.append(fig) or path)
    rng = np.random.default_rng(0)
    ctrls = [f"ctrl{i}" for i in range(4)]
    runs = [SimpleNamespace(system="acts", controller=c, scenario=f"acts/s{j}", seed=s,
                            recorder=SimpleNamespace(position_error=list(rng.random(50))))
            for j in range(12) for c in ctrls for s in range(2)]
    run_plots.plot_error_histograms(runs, tmp_path / "h.png")
    forms = [SimpleNamespace(system="formation", controller=c, scenario=f"formation/s{j}",
                             seed=0, recorder=SimpleNamespace(
                                 time=[0.0, 1.0], bearing_error=[1.0, 0.1], threshold=0.05))
             for j in range(7) for c in ctrls[:2]]
    run_plots.plot_bearing_errors(forms, tmp_path / "b.png")
    for fig, n_axes in zip(figures, (12, 7), strict=True):
        axes = [ax for ax in fig.axes if ax.get_visible() and ax.axison]
        assert len(axes) == n_axes
        styles: dict[str, tuple] = {}
        for ax in axes:
            handles, labels = ax.get_legend_handles_labels()
            assert len(labels) <= run_plots.MAX_SERIES_PER_AXIS
            for handle, label in zip(handles, labels, strict=True):
                style = (str(handle.get_color() if hasattr(handle, "get_color")
                             else handle.get_edgecolor()), handle.get_linestyle())
                assert styles.setdefault(label, style) == style  # one style per series
        series = {k: v for k, v in styles.items() if k != "convergence threshold"}
        assert len(set(series.values())) == len(series)  # and distinct ones
    styles = run_plots.series_styles([f"c{i}" for i in range(25)])
    assert len({(s["color"], s["linestyle"]) for s in styles.values()}) == 25


@pytest.mark.integration
def test_workers_give_the_same_numbers(tmp_path) -> None:
    kwargs = {"scenarios": ["acts/hover", "formation/fov"],
              "controllers": ["backstepping", "bearing-gradient"], "seeds": 2,
              "progress": False}
    one = runner.run_benchmark(out_dir=tmp_path / "one", **kwargs)
    two = runner.run_benchmark(out_dir=tmp_path / "two", workers=2, **kwargs)
    assert len(one["runs"]) == 4 and one["runs"] == two["runs"]
    assert (tmp_path / "one" / "summary.md").read_text() == (
        tmp_path / "two" / "summary.md").read_text()
    with pytest.raises(ValueError, match="--workers 0"):
        runner.run_benchmark(out_dir=tmp_path / "bad", workers=0, **kwargs)


@pytest.mark.integration
def test_experiment_rows_in_workers_are_the_rows_here() -> None:
    from multilift.evaluation.experiments import run_experiments

    entries = [{"name": "acts/dynamic-limit", "values": [45]}]
    here = run_experiments(entries, None, progress=False)
    there = run_experiments(entries, None, progress=False, workers=2)
    assert here == there and len(here["acts/dynamic-limit"]) == 1
