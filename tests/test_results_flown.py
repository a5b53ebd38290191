"""Results rows say how they were flown (env id, fidelity, action level, control rate),
and ``multilift bench --fidelity`` flies baselines and policies on another backend."""

import csv
import json
from pathlib import Path

import gymnasium as gym
import pytest

from multilift.cli import main
from multilift.evaluation.results_io import FLOWN_KEYS
from multilift.evaluation.runner import run_benchmark

pytestmark = pytest.mark.integration

ANALYTIC_POLICY = (Path(__file__).resolve().parents[1] / "training" / "policies"
                   / "acts-hover-analytic-ppo")


def flown(row: dict) -> dict:
    return {key: row[key] for key in FLOWN_KEYS}


def test_rows_record_the_env_they_flew(tmp_path):
    doc = run_benchmark(out_dir=tmp_path, scenarios=["acts/trig-50hz-noise"],
                        controllers=["backstepping"], seeds=1, progress=False,
                        fidelity="ideal_thrust")
    env = gym.make("multilift/ACTS-v1", scenario="acts/trig-50hz-noise",
                   action_level="thrust_vector", fidelity="ideal_thrust")
    expected = {"env_id": "multilift/ACTS-v1", "fidelity": "ideal_thrust",
                "action_level": env.unwrapped.action_level,
                "control_rate_hz": pytest.approx(1.0 / env.unwrapped.dt)}
    env.close()
    assert expected["control_rate_hz"] == 50.0  # the scenario's rate, not the default 100 Hz
    (row,) = doc["runs"]
    assert flown(row) == expected and doc["config"]["fidelity"] == "ideal_thrust"
    with open(tmp_path / "results.csv", newline="") as fh:
        (line,) = list(csv.DictReader(fh))
    assert line["env_id"] == "multilift/ACTS-v1" and line["fidelity"] == "ideal_thrust"
    assert line["action_level"] == "thrust_vector" and float(line["control_rate_hz"]) == 50.0
    summary = (tmp_path / "summary.md").read_text()
    assert "Flown in `multilift/ACTS-v1`." in summary
    assert "| ideal_thrust, thrust_vector, 50 Hz |" in summary
    # A resume with another fidelity flies the run again; with the same one it reuses it.
    again = run_benchmark(out_dir=tmp_path, scenarios=["acts/trig-50hz-noise"],
                          controllers=["backstepping"], seeds=1, progress=False, resume=True)
    assert again["runs"][0]["fidelity"] == "rigid_body"


@pytest.mark.parametrize("fidelity", [None, "rigid_body"])
def test_analytic_policy_flies_on_the_backend_asked_for(tmp_path, fidelity):
    doc = run_benchmark(out_dir=tmp_path, policy_path=str(ANALYTIC_POLICY), seeds=1,
                        controllers=["backstepping"], progress=False, fidelity=fidelity)
    rows = {row["controller"]: row for row in doc["runs"]}
    policy = rows["policy:acts-hover-analytic-ppo"]
    assert flown(policy) == {"env_id": "multilift/ACTS-v1",
                             "fidelity": fidelity or "analytic", "action_level": "velocity",
                             "control_rate_hz": 100.0}
    assert rows["backstepping"]["fidelity"] == "rigid_body"
    assert rows["backstepping"]["action_level"] == "thrust_vector"
    assert policy["metrics"]["success"] is True


def test_cli_fidelity_refuses_what_a_system_does_not_model(tmp_path, capsys):
    out = str(tmp_path / "out")
    assert main(["bench", "--systems", "fpr", "--seeds", "1", "--fidelity", "analytic",
                 "--out", out]) == 2
    err = capsys.readouterr().err
    assert "--fidelity analytic" in err and "allowed for acts, flycrane, cableteam" in err
    assert main(["bench", "--systems", "formation", "--seeds", "1", "--fidelity",
                 "ideal_thrust", "--out", out]) == 2
    assert "--fidelity ideal_thrust" in capsys.readouterr().err
    assert main(["bench", "--seeds", "1", "--fidelity", "exact", "--out", out]) == 2
    assert "rigid_body, ideal_thrust, analytic" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()  # refused before anything is written
    with pytest.raises(ValueError, match="experiments"):
        run_benchmark(out_dir=out, seeds=1, experiments=True, fidelity="ideal_thrust",
                      progress=False)


def test_journal_lines_without_how_they_flew_are_flown_again(tmp_path):
    run_benchmark(out_dir=tmp_path, scenarios=["acts/hover"], controllers=["backstepping"],
                  seeds=1, progress=False)
    journal = tmp_path / "runs.jsonl"
    (entry,) = [json.loads(line) for line in journal.read_text().splitlines()]
    old_row = {k: v for k, v in entry["row"].items() if k not in FLOWN_KEYS}
    journal.write_text(json.dumps({**entry, "key": entry["key"][:4], "row": old_row}) + "\n")
    from multilift.evaluation.results_io import RunJournal

    assert RunJournal(tmp_path, resume=True).finished == {}
