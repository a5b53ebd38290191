"""The documentation's results pages: tables generated from results.json files."""

import importlib.util
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
_spec = importlib.util.spec_from_file_location("results_pages",
                                               DOCS / "scripts" / "results_pages.py")
results_pages = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(results_pages)


def _write(folder: Path, doc: dict, command: str = "multilift bench --seeds 3",
           extra: str = "") -> Path:
    folder.mkdir()
    (folder / "results.json").write_text(json.dumps(doc))
    (folder / "page.yaml").write_text(f"title: T\nabout: A text.\ncommand: {command}\n{extra}")
    return folder


def _cells(text: str) -> dict[str, list[str]]:
    rows = [line.strip("|").split("|") for line in text.splitlines() if line.startswith("| ")]
    return {row[0].strip().strip("`"): [c.strip() for c in row[1:]] for row in rows}


def test_table_is_mean_and_std_over_the_seeds(tmp_path):
    rng = np.random.default_rng(0)
    errors = rng.uniform(0.001, 0.01, size=(2, 3))
    runs = [{"system": "acts", "controller": c, "scenario": "acts/hover", "seed": s,
             "metrics": {"rms_position_error_m": float(errors[i, s]), "hinf_ratio_max": None}}
            for i, c in enumerate(["backstepping", "other"]) for s in range(3)]
    folder = _write(tmp_path / "r", {"schema": 1, "runs": runs, "versions": {"numpy": "x"},
                                     "git": "abc"})
    title, text = results_pages.results_page(folder)
    assert title == "T" and "multilift bench --seeds 3" in text
    cells = _cells(text)
    assert cells["metric"] == ["backstepping<br>acts/hover", "other<br>acts/hover"]
    assert cells["seeds"] == ["0, 1, 2", "0, 1, 2"]
    assert cells["rms_position_error_m"] == [
        f"{row.mean():.4g} ± {row.std():.2g}" for row in errors]
    assert "hinf_ratio_max" not in cells  # recorded by no run


def test_table_says_how_the_runs_were_flown(tmp_path):
    flown = {"env_id": "multilift/ACTS-v1", "action_level": "velocity", "control_rate_hz": 100.0}
    runs = [{"system": "acts", "controller": c, "scenario": "acts/hover", "seed": 0,
             "fidelity": f, **flown, "metrics": {"rms_position_error_m": 0.003}}
            for c, f in (("backstepping", "rigid_body"), ("policy:p", "analytic"))]
    folder = _write(tmp_path / "r", {"schema": 1, "runs": runs})
    cells = _cells(results_pages.results_page(folder)[1])
    assert cells["fidelity"] == ["rigid_body", "analytic"]
    assert cells["env_id"] == ["multilift/ACTS-v1"] * 2
    assert cells["control_rate_hz"] == ["100.0"] * 2


def test_refuses_another_schema(tmp_path):
    folder = _write(tmp_path / "r", {"schema": 2, "runs": []})
    with pytest.raises(ValueError, match="schema 2, expected 1"):
        results_pages.results_page(folder)
    folder = _write(tmp_path / "e", {"schema": 1, "runs": [], "experiments": {"x": []}})
    with pytest.raises(ValueError, match="no runs and no experiment rows"):
        results_pages.results_page(folder)


def test_listed_metrics_give_one_row_per_controller_and_scenario(tmp_path):
    runs = [{"system": "acts", "controller": c, "scenario": sc, "seed": s,
             "fidelity": "rigid_body",
             "metrics": {"success": s != 1, "rms_position_error_m": 0.001 * (s + 1)}}
            for c, sc in (("backstepping", "acts/hover"), ("other", "acts/fault-motor"))
            for s in range(3)]
    folder = _write(tmp_path / "r", {"schema": 1, "runs": runs},
                    extra="metrics: [success, rms_position_error_m]\n")
    cells = _cells(results_pages.results_page(folder)[1])
    assert cells["controller"][-2:] == ["`success`", "`rms_position_error_m`"]
    assert cells["backstepping"][:3] == ["acts/hover", "0–2", "rigid_body"]
    assert cells["backstepping"][3:] == ["2/3", f"0.002 ± {np.std([1, 2, 3]) * 1e-3:.2g}"]
    assert cells["other"][0] == "acts/fault-motor"
    (folder / "page.yaml").write_text("title: T\nabout: A.\ncommand: c\nmetrics: [nope]\n")
    with pytest.raises(ValueError, match=r"\['nope'\] recorded by no run"):
        results_pages.results_page(folder)


def test_experiment_rows_are_tables_beside_the_papers_values(tmp_path):
    runs = [{"system": "acts", "controller": "backstepping", "scenario": "acts/hover",
             "seed": 0, "metrics": {"rms_position_error_m": 0.003}}]
    rows = [{"controller": "backstepping", "mass_kg": m, "theta_crash_deg": 60.0 + m,
             "theta_at_failure_deg": [60.0, 61.5, None], "paper_theta_crash_deg": 70}
            for m in (1.15, 2.15)]
    for i, with_runs in enumerate((runs, [])):  # `multilift bench --experiments`: no runs
        folder = _write(tmp_path / f"r{i}", {"schema": 1, "runs": with_runs,
                                             "experiments": {"acts/wrench-limit": rows}})
        text = results_pages.results_page(folder)[1]
        assert "## Experiment `acts/wrench-limit`" in text
        assert ("rms_position_error_m" in text) == bool(with_runs)
        cells = _cells(text)
        assert cells["backstepping"][:4] == ["2.15", "62.15", "60 / 61.5 / –", "70"]  # last


def test_a_benchmark_table_file_makes_its_page(tmp_path):
    folder = tmp_path / "t"
    folder.mkdir()
    (folder / "page.yaml").write_text("title: Speed\nabout: A text.\n")
    (folder / "table.json").write_text(json.dumps({
        "schema": 1, "command": "python benchmarks/x.py --n 3", "machine": "machine: 2 CPUs",
        "git": "abc", "tables": [{"title": "Rates", "columns": ["n", "steps/s"],
                                  "rows": [["3", "1,234"]]}]}))
    title, text = results_pages.results_page(folder)
    assert title == "Speed" and "python benchmarks/x.py --n 3" in text and "## Rates" in text
    assert _cells(text)["3"] == ["1,234"] and "at git `abc` on 2 CPUs" in text


def test_a_benchmark_records_its_tables_and_command(tmp_path, monkeypatch, capsys):
    monkeypatch.syspath_prepend(str(DOCS.parent / "benchmarks"))
    from _tables import Tables

    monkeypatch.setattr(sys, "argv", [str(DOCS.parent / "benchmarks" / "x.py")])
    tables = Tables(["--save", str(tmp_path), "--n", "3", "--label", "one agent's"])
    tables.table("Rates", ["n", "steps/s"])
    tables.row("3", "1,234")
    with pytest.raises(ValueError, match="row of 1 cells in 'Rates', which has 2 columns"):
        tables.row("3")
    tables.save(str(tmp_path))
    doc = json.loads((tmp_path / "table.json").read_text())
    assert doc["command"] == "python benchmarks/x.py --n 3 --label \"one agent's\""
    assert doc["tables"] == [{"title": "Rates", "columns": ["n", "steps/s"],
                              "rows": [["3", "1,234"]]}]
    assert "| 3 | 1,234 |" in capsys.readouterr().out


def test_every_committed_results_folder_makes_a_page():
    folders = [p for p in (DOCS / "results" / "data").iterdir() if p.is_dir()]
    assert folders
    for folder in folders:
        title, text = results_pages.results_page(folder)
        assert title and ("multilift bench" in text or "python benchmarks/" in text)


def test_hand_written_results_pages_hold_no_measured_table():
    """Measured numbers are generated from committed files, never typed into a table."""
    pages = sorted((DOCS / "results").rglob("*.md"))
    assert pages
    for page in pages:
        rows = [line for line in page.read_text(encoding="utf-8").splitlines()
                if line.lstrip().startswith("|") and re.search(r"\d", line)]
        assert not rows, f"{page.name}: a table row with digits, {rows[0]!r}"


def test_a_committed_policy_page_gives_its_bench_command_and_numbers(tmp_path):
    runs = [{"system": "acts", "controller": c, "scenario": "acts/hover", "seed": s,
             "fidelity": "rigid_body",
             "metrics": {"rms_position_error_m": 0.001 * (s + 1), "failure_reason": "x"}}
            for c in ("backstepping", "policy:run") for s in (7, 8)]
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "results.json").write_text(json.dumps(
        {"schema": 1, "runs": runs, "config": {"seeds": [7, 8], "fidelity": "rigid_body"}}))
    (folder / "run.json").write_text(json.dumps(
        {"algorithm": "PPO", "env_id": "multilift/ACTS-v1", "trained_timesteps": 1000,
         "config_file": "configs/train/x.yaml", "env_kwargs": {"scenario": "acts/hover"}}))
    title, text = results_pages.policy_page(folder)
    assert title == "Policy: run" and "multilift train configs/train/x.yaml" in text
    assert ("multilift bench --policy training/policies/run \\\n    --controllers backstepping"
            " \\\n    --fidelity rigid_body \\\n    --seeds 7 8") in text
    cells = _cells(text)
    assert cells["rms_position_error_m"] == ["0.0085 ± 0.0005"] * 2
    assert "failure_reason" not in cells  # text, not a number


def test_a_policy_page_gives_its_learning_curve(tmp_path):
    runs = [{"system": "acts", "controller": "policy:run", "scenario": "acts/hover",
             "seed": 7, "metrics": {"rms_position_error_m": 0.001}}]
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "results.json").write_text(json.dumps({"schema": 1, "runs": runs,
                                                     "config": {"seeds": [7]}}))
    (folder / "run.json").write_text(json.dumps(
        {"algorithm": "PPO", "env_id": "multilift/ACTS-v1", "trained_timesteps": 400000,
         "wall_time_s": 90.0, "env_kwargs": {"scenario": "acts/hover"}}))
    text = results_pages.policy_page(folder)[1]
    assert "## Learning curve" not in text  # no eval.csv
    (folder / "eval.csv").write_text("timesteps,rms_position_error_m\n200000,0.1234567\n"
                                     "400000,0.0034\n")
    text = results_pages.policy_page(folder)[1]
    assert "## Learning curve" in text and "1.5 min of wall time" in text
    assert _cells(text)["400,000"] == ["0.0034"] and _cells(text)["200,000"] == ["0.1235"]


def test_every_committed_policy_makes_a_page():
    folders = [p for p in (DOCS.parent / "training" / "policies").iterdir()
               if (p / "results.json").is_file()]
    assert len(folders) >= 10
    for folder in folders:
        title, text = results_pages.policy_page(folder)
        assert text.count("multilift bench --policy") == 1 and "rms_position_error_m" in text
