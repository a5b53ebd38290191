"""Solve time of the bearing-formation MPC per control step, on one core (issue 13).

For each team size n (``--sizes``, default 4, 8, 10) the MPC flies the env from a random
start (``formation/converge-n4`` with ``n_agents = n``, the default cyclic graph with three
neighbours, 20 Hz control, horizon 10) for ``--steps`` control periods, decentralized and
centralized in turn on the same seed. Each QP's wall time (assembly of the linearised
problem, OSQP set-up and solve; ``BearingMPC.solve_times``) is recorded. The table gives
the median and 95th percentile of one agent's QP (decentralized: the time each agent's
computer spends per step, 4 N_p = 40 variables plus one slack per soft constraint) and of
the one centralized QP (4 n N_p variables), against the 50 ms of a 20 Hz loop.

Run with one thread: ``OMP_NUM_THREADS=1 python benchmarks/formation_mpc.py``.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

import multilift  # noqa: F401
from multilift.controllers.bearing_mpc import BearingMPC
from multilift.envs.systems.formation import BearingFormationEnv

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402

PERIOD_MS = 50.0  # 20 Hz


def solve_times(n: int, centralized: bool, steps: int, seed: int) -> tuple[list[float], int]:
    """QP wall times (s) over ``steps`` control periods, and the QP size (variables)."""
    env = BearingFormationEnv(scenario="formation/converge-n4", config={
        "n_agents": n, "desired": {"size_m": 1.5 + 0.35 * n},
        "task": {"start_spread_m": 1.5 + 0.35 * n}})
    ctrl = BearingMPC.from_config(env.config, {"centralized": centralized})
    env.reset(seed=seed)
    ctrl.reset()
    for _ in range(steps):
        command = ctrl.compute(env.measurement(), env.reference())
        _, _, terminated, truncated, _ = env.step(
            np.clip(env.action_map.to_normalized(command), -1, 1))
        if terminated or truncated:
            break
    size = 4 * ctrl.gains.horizon * (n if centralized else 1)
    return ctrl.solve_times, size


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="4,8,10")
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(describe())
    print(f"| n | QP | variables | QPs | median (ms) | p95 (ms) | per step, all agents "
          f"in series: median (ms) | fits {PERIOD_MS:.0f} ms |")
    print("|---|---|---|---|---|---|---|---|")
    for n in (int(s) for s in args.sizes.split(",")):
        for centralized in (False, True):
            times, size = solve_times(n, centralized, args.steps, args.seed)
            ms = 1e3 * np.asarray(times)
            per_qp = 1 if centralized else n
            step = ms[: ms.size // per_qp * per_qp].reshape(-1, per_qp).sum(axis=1)
            p95 = float(np.percentile(ms, 95))
            kind = "centralized" if centralized else "one agent's"
            print(f"| {n} | {kind} | {size} (+ slacks) | {ms.size} | {np.median(ms):.2f} | "
                  f"{p95:.2f} | {np.median(step):.2f} | {'yes' if p95 < PERIOD_MS else 'no'} |")


if __name__ == "__main__":
    main()
