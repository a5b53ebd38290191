"""Env-steps per second of the bearing formation: the single env beside the batch.

For each batch size N (``--sizes``, default 1, 16, 64, 256) one process times, in turn on
the same machine, ``--steps`` control periods of one :class:`BearingFormationEnv` (reset
when an episode ends) and of :class:`FormationVectorEnv` with N copies (``NEXT_STEP``
autoreset), both on ``--scenario`` (default ``formation/converge-n4``) with seeded random
actions, ``--repeats`` times after a warm-up; the table gives the medians of env-steps/s
(the batch: N copies x steps / wall time) and the share of the batch's step spent outside
its compiled physics (the action map, the compiled post-step of every copy, drawing each
copy's sensing noise, the resets and ``info``).

Run: ``NUMBA_NUM_THREADS=k python benchmarks/formation_step.py`` (the batch's physics
runs in k numba threads).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numba
import numpy as np

import multilift  # noqa: F401
from multilift.envs.systems.formation import BearingFormationEnv
from multilift.envs.systems.formation_vector import FormationVectorEnv

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402


def single_rate(scenario: str, steps: int, seed: int) -> float:
    """Env-steps/s of one single env over ``steps`` periods."""
    env = BearingFormationEnv(scenario=scenario)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, (steps,) + env.action_space.shape)
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def batch_rate(venv: FormationVectorEnv, steps: int, seed: int) -> tuple[float, float]:
    """Env-steps/s of the batch over ``steps`` periods, and the share outside its physics."""
    venv.reset(seed=seed)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, (steps,) + venv.action_space.shape)
    physics = 0.0
    run = venv.batch.step

    def timed(rows: np.ndarray) -> None:
        nonlocal physics
        t0 = time.perf_counter()
        run(rows)
        physics += time.perf_counter() - t0

    venv.batch.step = timed  # type: ignore[method-assign]
    start = time.perf_counter()
    for a in actions:
        venv.step(a)
    wall = time.perf_counter() - start
    venv.batch.step = run  # type: ignore[method-assign]
    return venv.num_envs * steps / wall, 1.0 - physics / wall


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="1,16,64,256")
    parser.add_argument("--scenario", default="formation/converge-n4")
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(describe())
    print(f"scenario {args.scenario}, {args.steps} steps x {args.repeats} repeats, "
          f"numba threads {numba.get_num_threads()}; medians")
    single_rate(args.scenario, 5, args.seed)  # warm-up: compiles or loads the kernels
    print("| N | single env (steps/s) | batch (env-steps/s) | batch / single | "
          "batch time outside the physics |")
    print("|---|---|---|---|---|")
    for num in (int(s) for s in args.sizes.split(",")):
        venv = FormationVectorEnv(BearingFormationEnv, num, scenario=args.scenario)
        batch_rate(venv, 2, args.seed)  # warm-up
        singles, batches, shares = [], [], []
        for rep in range(args.repeats):
            singles.append(single_rate(args.scenario, args.steps, args.seed + rep))
            rate, share = batch_rate(venv, args.steps, args.seed + rep)
            batches.append(rate)
            shares.append(share)
        s, b = statistics.median(singles), statistics.median(batches)
        print(f"| {num} | {s:.0f} | {b:.0f} | {b / s:.2f} | "
              f"{100 * statistics.median(shares):.0f} % |")
        venv.close()


if __name__ == "__main__":
    main()
