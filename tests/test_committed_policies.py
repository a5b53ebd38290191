"""Every committed policy still flies as its run documents (slow: ``./run test-slow``).

A run folder under ``training/policies/`` holds ``results.json``: what ``multilift bench
--policy training/policies/RUN --seeds 100 ... 109`` (the command of the README's table)
measured on the held-out seeds, one row per (controller, scenario, seed). Here the
policy flies the first of those seeds on the scenario it was trained on, in the env its
``run.json`` rebuilds, and its RMS load error must stay within 1.5x of the documented
value of that seed (either way: a change of the env's physics, spaces or observation
order shows as a drift, whatever its sign), and it must not crash where it did not.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from multilift.evaluation.episodes import run_policy_episode  # noqa: E402
from multilift.evaluation.policies import load_policy_run  # noqa: E402

pytestmark = pytest.mark.slow

POLICIES = Path(__file__).resolve().parents[1] / "training" / "policies"
RUNS = sorted(p.name for p in POLICIES.iterdir() if (p / "run.json").is_file())
#: How far the error flown today may be from the documented one (a factor, either way).
TOLERANCE = 1.5


def documented_row(run_name: str, scenario: str) -> dict:
    """The documented run of the policy on its training scenario, first held-out seed."""
    path = POLICIES / run_name / "results.json"
    assert path.is_file(), (f"{run_name} has no results.json: multilift bench --policy "
                            f"training/policies/{run_name} --seeds 100 ... 109, then copy it")
    doc = json.loads(path.read_text())
    rows = {r["seed"]: r for r in doc["runs"]
            if r["controller"] == f"policy:{run_name}" and r["scenario"] == scenario}
    seed = doc["config"]["seeds"][0]
    assert seed in rows, f"{path}: no row of policy:{run_name} on {scenario}, seed {seed}"
    return rows[seed]


def test_every_committed_policy_is_tested():
    assert len(RUNS) >= 6, RUNS


@pytest.mark.parametrize("run_name", RUNS)
def test_a_held_out_seed_flies_within_its_documented_error(run_name):
    run = load_policy_run(POLICIES / run_name)
    config = run.record["config"]
    scenario = run.scenario
    assert isinstance(scenario, str)  # the committed runs train on named scenarios
    row = documented_row(run_name, scenario)
    seed = row["seed"]
    # Held out: neither the training copies' seeds nor the evaluation seeds (selection).
    assert seed not in range(config["seed"], config["seed"] + config["n_envs"])
    assert seed not in config["eval_seeds"]
    flown = run_policy_episode(run, None, seed).metrics
    documented = row["metrics"]
    assert flown["crashed"] == documented["crashed"]
    error, expected = flown["rms_position_error_m"], documented["rms_position_error_m"]
    assert expected / TOLERANCE <= error <= expected * TOLERANCE, (
        f"{run_name} on {scenario}, seed {seed}: RMS load error {error * 1e3:.3f} mm, "
        f"documented {expected * 1e3:.3f} mm (results.json)")
