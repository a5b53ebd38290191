"""The batch's threading choice: same results in every mode, the faster mode chosen."""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
import pytest

import multilift  # noqa: F401
from multilift.envs.core.batch_threads import PROBE_EVERY, BatchScheduler

LONG_HOVER = {"base": "hover", "task": {"kind": "hover", "duration_s": 1.0e6}}


def _sleeper(seconds: float, calls: list[str], name: str):
    def step(rows: np.ndarray, desc: np.ndarray, steps: int) -> int:
        calls.append(name)
        time.sleep(seconds)
        return 0
    return step


def test_auto_runs_the_faster_mode_and_keeps_probing():
    calls: list[str] = []
    sched = BatchScheduler("auto", chunk=0)
    slow_par, fast_ser = _sleeper(0.004, calls, "par"), _sleeper(0.0005, calls, "ser")
    rows = np.arange(4)
    for _ in range(4 + 3 * PROBE_EVERY):
        sched.run(fast_ser, slow_par, rows, np.zeros(1, np.int64), 6)
    tail = calls[4:]
    assert tail.count("par") <= 4  # only the periodic probes
    assert tail.count("par") >= 2  # ... which keep happening
    assert sched.using == "serial"
    calls.clear()
    sched2 = BatchScheduler("auto", chunk=0)
    for _ in range(40):
        sched2.run(_sleeper(0.004, calls, "ser"), _sleeper(0.0005, calls, "par"), rows,
                   np.zeros(1, np.int64), 6)
    assert calls[4:].count("ser") <= 2 and sched2.using == "parallel"


def test_fixed_modes_and_reads():
    calls: list[str] = []
    ser, par = _sleeper(0.0, calls, "ser"), _sleeper(0.0, calls, "par")
    rows, desc = np.arange(3), np.zeros(1, np.int64)
    BatchScheduler("parallel", chunk=1).run(ser, par, rows, desc, 6)
    BatchScheduler("serial").run(ser, par, rows, desc, 6)
    BatchScheduler("parallel").run(ser, par, rows, desc, 0)  # a read: serial
    assert calls == ["par", "ser", "ser"]
    with pytest.raises(ValueError, match="MULTILIFT_BATCH_THREADS"):
        BatchScheduler("fast")
    with pytest.raises(ValueError, match="MULTILIFT_BATCH_CHUNK"):
        BatchScheduler("auto", chunk=-1)


@pytest.mark.parametrize("env_id", ["multilift/ACTS-v1", "multilift/FlyCrane-v1"])
def test_every_mode_steps_the_batch_bit_for_bit_alike(monkeypatch, env_id):
    results = []
    for mode, chunk in (("serial", "0"), ("parallel", "0"), ("parallel", "1"), ("auto", "1")):
        monkeypatch.setenv("MULTILIFT_BATCH_THREADS", mode)
        monkeypatch.setenv("MULTILIFT_BATCH_CHUNK", chunk)
        venv = gym.make_vec(env_id, num_envs=4, vectorization_mode="vector_entry_point",
                            scenario=LONG_HOVER, compute_capacity_margin=True)
        assert venv.unwrapped._kernel.scheduler.mode == mode
        venv.reset(seed=3)
        rng = np.random.default_rng(0)
        out = []
        for _ in range(8):
            obs, rew, _, _, info = venv.step(rng.uniform(-0.3, 0.3, venv.action_space.shape))
            out.append((obs.copy(), rew.copy(), info["capacity_margin"].copy()))
        results.append(out)
        venv.close()
    for other in results[1:]:
        for (o1, r1, g1), (o2, r2, g2) in zip(results[0], other, strict=True):
            assert np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(g1, g2)
