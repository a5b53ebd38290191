"""`multilift bench --ray`: the benchmark's runs as Ray tasks on a local 2-CPU Ray.

Opt-in set ``-m distributed`` (``./run test-distributed``), skipped where Ray is absent.
"""

import json

import pytest

ray = pytest.importorskip("ray")

from multilift.cli import main  # noqa: E402
from multilift.evaluation import runner  # noqa: E402
from multilift.evaluation.ray_session import ray_session  # noqa: E402
from multilift.evaluation.runner import run_benchmark  # noqa: E402

pytestmark = [pytest.mark.distributed, pytest.mark.integration]

#: A small sweep: 6 runs (hover: backstepping; comm-loss: both baselines) x 2 seeds.
SWEEP = {"scenarios": ["acts/hover", "acts/comm-loss"],
         "controllers": ["backstepping", "backstepping-decentralized"], "seeds": 2}




@pytest.fixture(scope="module")
def local_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    doc = run_benchmark(out_dir=out, progress=False, **SWEEP)
    return out, doc


def _files(out):
    return {name: (out / name).read_text() for name in ("results.csv", "summary.md")}


def test_sweep_on_ray_writes_the_local_runners_files_and_numbers(local_ray, local_results,
                                                                  tmp_path):
    out, local = local_results
    doc = run_benchmark(out_dir=tmp_path, progress=False, ray_address="local", **SWEEP)
    assert len(doc["runs"]) == 6
    assert doc["runs"] == local["runs"]  # same order, same numbers, bit for bit
    assert json.loads((tmp_path / "results.json").read_text())["runs"] == local["runs"]
    assert _files(tmp_path) == _files(out)
    assert local_ray.is_initialized()  # a Ray it did not start is left running


def test_interrupted_ray_bench_resumes_flying_only_the_rest(local_ray, local_results,
                                                            tmp_path, monkeypatch):
    _, local = local_results
    added, interrupt_after = [], [3]
    journal_add = runner.RunJournal.add

    def add_then_interrupt(self, key, result):
        journal_add(self, key, result)
        added.append(key)
        if len(added) == interrupt_after[0]:
            raise KeyboardInterrupt

    monkeypatch.setattr(runner.RunJournal, "add", add_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        run_benchmark(out_dir=tmp_path, progress=False, ray_address="local", **SWEEP)
    assert not (tmp_path / "results.json").exists()
    assert (tmp_path / "runs.jsonl").read_text().count("\n") == 3
    first = list(added)
    added.clear()
    interrupt_after[0] = None
    doc = run_benchmark(out_dir=tmp_path, progress=False, ray_address="local", resume=True,
                        **SWEEP)
    assert len(added) == 3 and not set(added) & set(first)  # only the other three flew
    assert doc["runs"] == local["runs"]


def test_experiment_rows_on_ray_are_the_rows_flown_here(local_ray, monkeypatch):
    from multilift.evaluation import experiments as exp

    # Two of the six loads of the wrench-limit experiment (each row is one Ray task).
    monkeypatch.setitem(exp.EXPERIMENTS, "acts/wrench-limit",
                        (exp.wrench_limit_row, (1.15, 2.15)))
    here = exp.run_experiments(["acts/wrench-limit"], None, progress=False)
    there = exp.run_experiments(["acts/wrench-limit"], None, progress=False,
                                ray_address="local")
    assert there == here
    rows = here["acts/wrench-limit"]
    assert [r["mass_kg"] for r in rows] == [1.15, 2.15]
    assert rows[0]["theta_crash_deg"] > rows[1]["theta_crash_deg"]  # heavier: lower limit


@pytest.fixture()
def no_ray():
    """No Ray running (the module's shared one is stopped: the tests below start their own)."""
    ray.shutdown()


def test_cli_bench_ray_starts_and_stops_its_own_local_ray(no_ray, tmp_path, capsys):
    code = main(["bench", "--ray", "--scenarios", "acts/hover", "--controllers",
                 "backstepping", "--seeds", "1", "--out", str(tmp_path)])
    assert code == 0
    assert "1 runs written" in capsys.readouterr().out
    assert not ray.is_initialized()  # it started this one, so it shut it down


def test_unreachable_cluster_is_a_clear_error(no_ray, capsys, tmp_path):
    code = main(["bench", "--ray", "127.0.0.1:1", "--scenarios", "acts/hover",
                 "--controllers", "backstepping", "--seeds", "1", "--out", str(tmp_path)])
    assert code == 2
    assert "127.0.0.1:1" in capsys.readouterr().err


def test_blank_address_and_bad_cpus_are_refused(no_ray):
    with pytest.raises(ValueError, match="blank"), ray_session(" "):
        pass
    with pytest.raises(ValueError, match="num_cpus"), ray_session("local", num_cpus=0):
        pass
