"""Cost per control step of backstepping-gamma beside plain backstepping.

Both controllers fly ``acts/dynamic-limit`` at the 45 deg shape and a 4 m/s^2 peak
(the shaper is busy: it tilts the cone there) through the runner's path
(``ControllerPolicy``); ``--record`` (measurement, reference) pairs of the
backstepping-gamma run are kept. Then ``compute`` of each controller is timed call by call
(``perf_counter_ns``) over the recorded pairs, in blocks of ``--block`` calls alternating
between the two (same machine load). backstepping-gamma's shaper keeps state, so it is
reset and replays the pairs in order from the first. The table gives the median and
99th percentile of one call (µs) and the shaper's own share (the median difference).

Usage::

    python benchmarks/gamma_shaper.py [--calls 3000] [--block 300] [--record 300]
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import time
from typing import Any

import numpy as np

import multilift  # noqa: F401
from multilift.controllers.registry import get_controller_spec
from multilift.evaluation.episodes import make_env
from multilift.evaluation.experiments import dynamic_scenario
from multilift.evaluation.policies import ControllerPolicy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402

NAMES = ("backstepping", "backstepping-gamma")


def record(count: int) -> list[tuple[dict[str, Any], Any]]:
    """(measurement, reference) pairs of a closed-loop backstepping-gamma run."""
    env = make_env("acts", dynamic_scenario(45.0, 4.0), "thrust_vector")
    u: Any = env.unwrapped
    ctrl = get_controller_spec("backstepping-gamma").build(u.nominal_config(), None)
    policy = ControllerPolicy(ctrl, env)
    policy.reset()
    obs, _ = env.reset(seed=0)
    pairs = []
    for _ in range(count):
        pairs.append((copy.deepcopy(u.measurement()), copy.deepcopy(u.reference())))
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        if terminated or truncated:
            break
    env.close()
    return pairs


def main(argv: list[str] | None = None) -> None:
    """Time both controllers on the recorded pairs and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=3000, help="calls per controller")
    parser.add_argument("--block", type=int, default=300, help="calls per alternating block")
    parser.add_argument("--record", type=int, default=300, help="recorded steps")
    args = parser.parse_args(argv)
    print(describe())
    pairs = record(args.record)
    env = make_env("acts", dynamic_scenario(45.0, 4.0), "thrust_vector")
    cfg = env.unwrapped.nominal_config()
    ctrls = {name: get_controller_spec(name).build(cfg, None) for name in NAMES}
    times: dict[str, list[int]] = {name: [] for name in NAMES}
    cursor = dict.fromkeys(NAMES, 0)
    while min(len(t) for t in times.values()) < args.calls:
        for name, ctrl in ctrls.items():
            for _ in range(args.block):
                k = cursor[name] % len(pairs)
                if k == 0:
                    ctrl.reset()
                m, ref = pairs[k]
                start = time.perf_counter_ns()
                ctrl.compute(m, ref)
                times[name].append(time.perf_counter_ns() - start)
                cursor[name] += 1
    med = {name: float(np.median(t)) / 1e3 for name, t in times.items()}
    print(f"\n{len(pairs)} recorded steps of acts/dynamic-limit (45 deg, 4 m/s^2), "
          f"{args.calls} calls each, blocks of {args.block}\n")
    print("| controller | median µs/step | p99 µs/step | steps/s at the median |")
    print("|---|---|---|---|")
    for name, t in times.items():
        print(f"| {name} | {med[name]:.0f} | {np.percentile(t, 99) / 1e3:.0f} | "
              f"{1e6 / med[name]:.0f} |")
    print(f"\nshaper's own cost (median difference): "
          f"{med['backstepping-gamma'] - med['backstepping']:.0f} µs/step")


if __name__ == "__main__":
    main()
