"""Solve time of the bearing-formation MPC per control step, on one core (issues 13, 27).

For each team size n (``--sizes``, default 4, 8, 10) the MPC flies the env from a random
start (``formation/converge-n4`` with ``n_agents = n``, the default cyclic graph with three
neighbours, 20 Hz control, horizon 10) for ``--steps`` control periods, decentralized,
centralized in the sparse form and centralized in the condensed form in turn, each QP in
its fixed pattern (``qp_pattern: fixed``, the default: OSQP set up once and updated) and
as set up anew each step (``dynamic``, the form before issue 27), on the same seed, in one
process. Each QP's wall time (assembly of the linearised problem, OSQP's set-up or
update, and solve; ``BearingMPC.solve_times``) and the CPU time of its thread
(``solve_cpu_times``, which a shared, loaded machine inflates less) are recorded; the load
average is printed before and after. The table gives the median and 95th percentile of
one agent's QP (decentralized: the time each agent's computer spends per step, 4 N_p = 40
variables plus one slack per soft constraint) and of the one centralized QP (sparse:
8 n N_p inputs and states; condensed: 4 n N_p inputs), against the 50 ms of a 20 Hz loop.

Run with one thread: ``OMP_NUM_THREADS=1 python benchmarks/formation_mpc.py``; ``--qps
"one agent's"`` times those QPs only; ``--save DIR`` also writes the table as
``DIR/table.json`` (for the docs).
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
from _machine import describe, load_average  # noqa: E402
from _tables import Tables  # noqa: E402

PERIOD_MS = 50.0  # 20 Hz


#: The QPs compared: (label, gain overrides, variables per agent and step).
FORMS = (("one agent's, fixed pattern", {"centralized": False, "qp_pattern": "fixed"}, 4),
         ("one agent's, dynamic", {"centralized": False, "qp_pattern": "dynamic"}, 4),
         ("centralized, sparse, fixed pattern", {"centralized": True, "qp_form": "sparse",
                                                 "qp_pattern": "fixed"}, 8),
         ("centralized, sparse, dynamic", {"centralized": True, "qp_form": "sparse",
                                           "qp_pattern": "dynamic"}, 8),
         ("centralized, condensed, fixed pattern", {"centralized": True,
                                                    "qp_form": "condensed",
                                                    "qp_pattern": "fixed"}, 4),
         ("centralized, condensed, dynamic", {"centralized": True, "qp_form": "condensed",
                                              "qp_pattern": "dynamic"}, 4))


def solve_times(n: int, gains: dict[str, object], steps: int,
                seed: int) -> tuple[list[float], list[float], int]:
    """QP wall and CPU times (s) over ``steps`` control periods, and the horizon N_p."""
    env = BearingFormationEnv(scenario="formation/converge-n4", config={
        "n_agents": n, "desired": {"size_m": 1.5 + 0.35 * n},
        "task": {"start_spread_m": 1.5 + 0.35 * n}})
    ctrl = BearingMPC.from_config(env.config, gains)
    env.reset(seed=seed)
    ctrl.reset()
    for _ in range(steps):
        command = ctrl.compute(env.measurement(), env.reference())
        _, _, terminated, truncated, _ = env.step(
            np.clip(env.action_map.to_normalized(command), -1, 1))
        if terminated or truncated:
            break
    return ctrl.solve_times, ctrl.solve_cpu_times, ctrl.gains.horizon


def main(argv: list[str]) -> None:
    """Print the table (and save it with ``--save``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="4,8,10")
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--qps", default="",
                        help="only the QPs whose label contains this (e.g. \"one agent's\")")
    parser.add_argument("--save", metavar="DIR",
                        help="also write the table as DIR/table.json (for the docs)")
    args = parser.parse_args(argv)
    print(describe())
    tables = Tables(argv)
    tables.table(f"QP solve time, {args.steps} control periods, seed {args.seed}",
                 ["n", "QP", "variables", "QPs", "median (ms)", "p95 (ms)", "CPU median (ms)",
                  "per step, all agents in series: median (ms)", f"fits {PERIOD_MS:.0f} ms"])
    for n in (int(s) for s in args.sizes.split(",")):
        for kind, gains, per_step in (form for form in FORMS if args.qps in form[0]):
            times, cpu, horizon = solve_times(n, gains, args.steps, args.seed)
            ms = 1e3 * np.asarray(times)
            centralized = bool(gains["centralized"])
            size = per_step * horizon * (n if centralized else 1)
            per_qp = 1 if centralized else n
            step = ms[: ms.size // per_qp * per_qp].reshape(-1, per_qp).sum(axis=1)
            p95 = float(np.percentile(ms, 95))
            tables.row(str(n), kind, f"{size} (+ slacks)", str(ms.size),
                       f"{np.median(ms):.2f}", f"{p95:.2f}", f"{1e3 * np.median(cpu):.2f}",
                       f"{np.median(step):.2f}", "yes" if p95 < PERIOD_MS else "no")
    print(f"load avg after: {load_average()}")
    tables.save(args.save)

if __name__ == "__main__":
    main(sys.argv[1:])
