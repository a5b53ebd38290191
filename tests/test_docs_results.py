"""The documentation's results pages: tables generated from results.json files."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
_spec = importlib.util.spec_from_file_location("results_pages",
                                               DOCS / "scripts" / "results_pages.py")
results_pages = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(results_pages)


def _write(folder: Path, doc: dict, command: str = "multilift bench --seeds 3") -> Path:
    folder.mkdir()
    (folder / "results.json").write_text(json.dumps(doc))
    (folder / "page.yaml").write_text(f"title: T\nabout: A text.\ncommand: {command}\n")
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


def test_every_committed_results_folder_makes_a_page():
    folders = [p for p in (DOCS / "results" / "data").iterdir() if p.is_dir()]
    assert folders
    for folder in folders:
        title, text = results_pages.results_page(folder)
        assert title and "multilift bench" in text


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


def test_every_committed_policy_makes_a_page():
    folders = [p for p in (DOCS.parent / "training" / "policies").iterdir()
               if (p / "results.json").is_file()]
    assert len(folders) >= 10
    for folder in folders:
        title, text = results_pages.policy_page(folder)
        assert text.count("multilift bench --policy") == 1 and "rms_position_error_m" in text
