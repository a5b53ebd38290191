"""Per-call cost of the baseline controllers and the control rate each sustains on one core.

Realistic inputs: each controller first flies its system in closed loop through the
benchmark runner's path (``ControllerPolicy`` on the env's ``measurement()`` and
``reference()``) and records ``--record`` (measurement, reference) pairs along the
episode:

- ``ACTSBackstepping`` on ``acts/trig-50hz-noise`` (the paper's trigonometric study:
  mocap 150 Hz, 5 ms latency, +-1 mm / +-1 deg noise), 50 Hz outer loop;
- ``FlyCraneRobustController`` on ``flycrane/nominal`` (quintic to the paper's target,
  mocap 120 Hz, 5 ms, noise), 100 Hz.

Then ``compute(measurement, reference)`` is timed call by call (``perf_counter_ns``)
over the recorded pairs, cycling, in blocks of ``--block`` calls that alternate between
the two controllers (so both see the same machine load), for ``--calls`` calls each.
The table gives the median, 10th and 99th percentile of one call, the control rate one
core sustains at the median (1 / median) and at the 99th percentile, and the same for
``ControllerPolicy.predict`` (compute plus the action normalisation the runner adds).

A second table times the batched call (issue 17): for N = ``--sizes`` copies, N
recorded pairs are stacked into one batched measurement (arrays (N, ...)) and reference
(pos, vel, acc (N, k)), and ``compute`` on the batch is timed against N single calls
on the same copies, alternating, ``--repeats`` times; the table gives the median µs per
call and per copy of each, and their ratio. The batched result is checked equal to the
single calls first.

Usage::

    python benchmarks/controllers.py [--calls 20000] [--block 500] [--record 300]
        [--sizes 1,8,64,256] [--repeats 15] [--save DIR]
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import multilift  # noqa: F401
from multilift.controllers.registry import get_controller_spec
from multilift.envs.models.reference import Reference
from multilift.evaluation.policies import ControllerPolicy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402
from _tables import Tables  # noqa: E402

CASES = {
    "ACTSBackstepping": ("multilift/ACTS-v1", "backstepping", "acts/trig-50hz-noise"),
    "FlyCraneRobustController": ("multilift/FlyCrane-v1", "robust-kinematic",
                                 "flycrane/nominal"),
}
#: The papers' outer-loop rates, for comparison.
PAPER_RATE_HZ = {"ACTSBackstepping": 200.0, "FlyCraneRobustController": 100.0}


def record(env_id: str, controller: str, scenario: str, count: int
           ) -> tuple[Any, ControllerPolicy, list[tuple[dict, Any]], float]:
    """Fly the closed loop, keep ``count`` (measurement, reference) pairs."""
    spec = get_controller_spec(controller)
    env = gym.make(env_id, scenario=scenario, action_level=spec.action_level)
    u = env.unwrapped
    ctrl = spec.build(u.nominal_config(), u.scenario.controller_gains.get(controller))
    policy = ControllerPolicy(ctrl, env)
    policy.reset()
    obs, _ = env.reset(seed=0)
    pairs = []
    for _ in range(count):
        pairs.append((copy.deepcopy(u.measurement()), copy.deepcopy(u.reference())))
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            raise RuntimeError(f"{controller} on {scenario} ended after {len(pairs)} steps")
    return env, policy, pairs, 1.0 / u.dt


def time_block(fn: Callable[[Any, Any], Any], pairs: list, start: int, k: int,
               out: list[int]) -> None:
    n = len(pairs)
    clock = time.perf_counter_ns
    for i in range(start, start + k):
        meas, ref = pairs[i % n]
        t0 = clock()
        fn(meas, ref)
        out.append(clock() - t0)


def stack_pairs(pairs: list, start: int, n: int) -> tuple[dict, Reference]:
    """N consecutive recorded pairs as one batched measurement and reference."""
    chosen = [pairs[(start + e) % len(pairs)] for e in range(n)]
    keys = chosen[0][0].keys()
    meas = {k: np.stack([np.asarray(m[k], dtype=float) for m, _ in chosen]) for k in keys}
    refs = [r for _, r in chosen]
    ref = Reference(np.array([r.time for r in refs]), *(np.stack([getattr(r, f) for r in refs])
                                                         for f in ("pos", "vel", "acc")))
    return meas, ref


def time_batched(cases: dict, sizes: list[int], repeats: int, tables: Tables) -> None:
    """Print and keep in ``tables`` µs per call and per copy: N single calls, one batched."""
    tables.table(f"Batched compute: median of {repeats} alternating repeats; single = N "
                 "calls on the N copies one by one, batched = one call on (N, ...) arrays",
                 ["controller", "N", "single µs per step (N calls)", "single µs per copy",
                  "batched µs per call", "batched µs per copy", "speed-up"])
    clock = time.perf_counter_ns
    for name, case in cases.items():
        pairs, compute = case[2], case[5]
        for n in sizes:
            meas, ref = stack_pairs(pairs, 0, n)
            singles = [pairs[e % len(pairs)] for e in range(n)]
            expected = np.stack([compute(m, r) for m, r in singles])
            got = compute(meas, ref)
            if not np.allclose(got, expected, rtol=0, atol=1e-12):
                raise RuntimeError(f"{name}: batched N={n} differs from the single calls")
            inner = max(1, 2048 // n)  # calls per timing, so each lasts about a millisecond
            t_single, t_batch = [], []
            for _ in range(repeats):
                t0 = clock()
                for _ in range(max(1, inner // 8)):
                    for m, r in singles:
                        compute(m, r)
                t_single.append((clock() - t0) / max(1, inner // 8) / 1e3)
                t0 = clock()
                for _ in range(inner):
                    compute(meas, ref)
                t_batch.append((clock() - t0) / inner / 1e3)
            single, batch = float(np.median(t_single)), float(np.median(t_batch))
            tables.row(name, str(n), f"{single:,.1f}", f"{single / n:.2f}", f"{batch:,.1f}",
                       f"{batch / n:.2f}", f"{single / batch:.1f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--calls", type=int, default=20000, help="timed calls per controller")
    parser.add_argument("--block", type=int, default=500, help="calls per alternating block")
    parser.add_argument("--record", type=int, default=300,
                        help="closed-loop steps recorded as inputs")
    parser.add_argument("--sizes", default="1,8,64,256",
                        help="batch sizes N for the batched table (comma separated)")
    parser.add_argument("--repeats", type=int, default=15,
                        help="repeats per batch size (median reported)")
    parser.add_argument("--batched-only", action="store_true",
                        help="skip the per-call table, print only the batched one")
    parser.add_argument("--save", metavar="DIR",
                        help="also write the tables as DIR/table.json (for the docs)")
    args = parser.parse_args()
    print(describe())
    tables = Tables(sys.argv[1:])
    cases = {}
    for name, (env_id, controller, scenario) in CASES.items():
        env, policy, pairs, rate = record(env_id, controller, scenario, args.record)
        cases[name] = (env, policy, pairs, rate, scenario)
    timings: dict[tuple[str, str], list[int]] = {}
    for name, (_env, policy, pairs, _rate, _sc) in cases.items():
        ctrl = policy.controller
        # predict reads the env's present measurement; time it on the same inputs by
        # handing compute the recorded pair, plus the runner's normalisation.
        amap = policy.env.action_map

        def predict_like(meas: Any, ref: Any, ctrl: Any = ctrl, amap: Any = amap) -> Any:
            cmd = ctrl.compute(meas, ref)
            return np.clip(amap.to_normalized(cmd), -1.0, 1.0).astype(np.float32)

        timings[(name, "compute")] = []
        timings[(name, "predict")] = []
        cases[name] = cases[name] + (ctrl.compute, predict_like)
        time_block(ctrl.compute, pairs, 0, 200, [])  # warm-up
    time_batched(cases, [int(n) for n in args.sizes.split(",")], args.repeats, tables)
    if args.batched_only:
        for case in cases.values():
            case[0].close()
        tables.save(args.save)
        return
    done = 0
    while done < args.calls:
        k = min(args.block, args.calls - done)
        for name, case in cases.items():
            pairs, compute, predict_like = case[2], case[5], case[6]
            time_block(compute, pairs, done, k, timings[(name, "compute")])
            time_block(predict_like, pairs, done, k, timings[(name, "predict")])
        done += k
    tables.table(f"{args.calls} timed calls per controller, inputs recorded along "
                 f"{args.record} closed-loop steps, alternating blocks of {args.block}",
                 ["controller", "scenario (env rate)", "call", "median µs", "p10 µs", "p99 µs",
                  "rate at median (Hz, one core)", "rate at p99 (Hz)",
                  "paper's outer-loop rate", "core share at that rate"])
    for name, case in cases.items():
        scenario, rate = case[4], case[3]
        for what in ("compute", "predict"):
            us = np.array(timings[(name, what)]) / 1e3
            med, p10, p99 = np.median(us), np.percentile(us, 10), np.percentile(us, 99)
            label = "compute" if what == "compute" else "compute + normalise (runner)"
            tables.row(name, f"{scenario} ({rate:g} Hz)", label, f"{med:.1f}", f"{p10:.1f}",
                       f"{p99:.1f}", f"{1e6 / med:,.0f}", f"{1e6 / p99:,.0f}",
                       f"{PAPER_RATE_HZ[name]:g} Hz", f"{med * PAPER_RATE_HZ[name] / 1e6:.1%}")
    for case in cases.values():
        case[0].close()
    tables.save(args.save)


if __name__ == "__main__":
    main()
