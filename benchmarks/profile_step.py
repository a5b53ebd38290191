"""Where the time of one env step goes: an undistorted split, then a cProfile table.

Part 1 (no profiler, interleaved in chunks, medians over ``--repeats``) times on one env
at a fixed hover action, 100 Hz control (6 substeps):

- ``env.step`` of ``gymnasium.make(...)`` (wrappers included);
- ``env.unwrapped.step`` (no Gymnasium wrappers);
- the step kernel's one compiled call (``StepKernel.run``: action map, onboard loops,
  6 ``mj_step``, state and measurement rows, coordinates, observation, errors, reward
  terms), and the same call with 0 substeps (the compiled post-step alone);
- ``sim.step(command)``: the physics alone (onboard loops + 6 ``mj_step``) through
  ``CableSimulation``;
- ``mj_step(nstep=6)`` on a copy of the same model and state (the floor);
- the Python the env adds around the kernel, called one by one on the present state:
  the ``info`` dict, the reference ``trajectory(t)`` (sampled once per episode when it
  is constant, as hover is); and what a controller reads on top
  (``measurement()``, ``reference()``) or a user asks for (``physical_state()``).

Part 2 runs ``--steps`` env steps under cProfile and prints the functions with the
largest own time (µs per env step; cProfile inflates small Python functions, so read
its numbers as shares, and Part 1 as the absolute costs).

Usage::

    python benchmarks/profile_step.py [--system acts] [--fidelity rigid_body]
        [--steps 3000] [--repeats 5] [--top 25] [--save DIR]

With py-spy (``pip install py-spy`` in any venv, e.g. a peer's; it is a standalone
binary that samples this process without slowing its Python), record ``env.step`` alone
in a loop, then summarise the collapsed stacks (inclusive share of each function that
``step`` calls directly, and the leaf functions' self share)::

    py-spy record -r 1000 -f raw -o /tmp/acts.pyspy.txt -- \\
        python benchmarks/profile_step.py --only-step 20000
    python benchmarks/profile_step.py --summarise-pyspy /tmp/acts.pyspy.txt
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import statistics
import sys
import time
from collections.abc import Callable

import gymnasium as gym
import mujoco
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402
from _tables import Tables  # noqa: E402
from env_step import CONTROL_RATE_HZ, LONG_HOVER, SYSTEMS, hover_action  # noqa: E402

import multilift  # noqa: E402,F401


def make_env(system: str, fidelity: str) -> gym.Env:
    env_id, level = SYSTEMS[system]
    env = gym.make(env_id, fidelity=fidelity, action_level=level,
                   control_rate_hz=CONTROL_RATE_HZ, scenario=LONG_HOVER)
    env.reset(seed=0)
    return env


def split(env: gym.Env, action: np.ndarray, steps: int, repeats: int, chunk: int
          ) -> list[tuple[str, float]]:
    """Median µs per call of each stage (see the module docstring)."""
    u = env.unwrapped
    model, nsub = u.model, u.sim.n_substeps
    command = u.action_map.to_physical(np.clip(action, -1, 1))
    raw = mujoco.MjData(model)
    clipped = np.clip(np.asarray(action, dtype=float), -1, 1)
    stages: dict[str, Callable[[], object]] = {
        "env.step (wrapped)": lambda: env.step(action),
        "env.unwrapped.step": lambda: u.step(action),
        "sim.step (physics alone: onboard loops + 6 mj_step)": lambda: u.sim.step(command),
        "raw mj_step(nstep=6)": lambda: mujoco.mj_step(model, raw, nstep=nsub),
    }
    kern, rows = u._kernel, u._rows
    kern.actions[0] = clipped
    optional = {
        "StepKernel.run (one compiled call: action map .. reward terms)":
            lambda: kern.run(rows),
        "  StepKernel.run(n_substeps=0) (compiled post-step alone)":
            lambda: kern.run(rows, 0),
        "  _info (dict of the kernel's rows)":
            lambda: u._info(kern.scalars[0].tolist()),
        "  trajectory(t)": lambda: u.trajectory(float(u.data.time)),
        "controller reads: measurement() + reference()":
            lambda: (u.measurement(), u.reference()),
        "physical_state()": lambda: u.physical_state(),
    }
    for name, fn in optional.items():
        try:
            fn()
        except (AttributeError, TypeError) as err:  # the env's internals changed
            print(f"(skipping {name.strip()}: {err})")
            continue
        stages[name] = fn
    per_stage: dict[str, list[float]] = {k: [] for k in stages}
    for rep in range(repeats + 1):  # the first pass is a warm-up
        env.reset(seed=0)
        env.step(action)
        totals = dict.fromkeys(stages, 0.0)
        done = 0
        while done < steps:
            k = min(chunk, steps - done)
            mujoco.mj_copyData(raw, model, u.data)
            for name, fn in stages.items():
                t0 = time.perf_counter()
                for _ in range(k):
                    fn()
                totals[name] += time.perf_counter() - t0
            done += k
        if rep:
            for name in stages:
                per_stage[name].append(1e6 * totals[name] / steps)
    return [(name, statistics.median(v)) for name, v in per_stage.items()]


def profile(env: gym.Env, action: np.ndarray, steps: int, top: int, tables: Tables) -> None:
    """Print (and keep in ``tables``) the cProfile table of ``steps`` env steps."""
    for _ in range(200):
        env.step(action)
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    for _ in range(steps):
        env.step(action)
    prof.disable()
    wall = time.perf_counter() - t0
    stats = pstats.Stats(prof)
    rows = []
    for (path, line, func), (_cc, ncalls, tottime, cumtime, _callers) in stats.stats.items():
        short = path.split("multilift/")[-1] if "multilift/" in path else os.path.basename(path)
        rows.append((tottime, cumtime, ncalls, f"{short}:{line}({func})"))
    rows.sort(reverse=True)
    tables.table(f"cProfile: {steps} env steps, {1e6 * wall / steps:.0f} µs/step under the "
                 f"profiler; top {top} by own time",
                 ["function", "calls/step", "own µs/step", "cumulative µs/step", "own share"])
    total = sum(r[0] for r in rows)
    for tottime, cumtime, ncalls, name in rows[:top]:
        tables.row(f"`{name}`", f"{ncalls / steps:.0f}", f"{1e6 * tottime / steps:.1f}",
                   f"{1e6 * cumtime / steps:.1f}", f"{tottime / total:.1%}")


def summarise_pyspy(path: str, top: int) -> None:
    """Tables from py-spy's raw (collapsed) output of an ``--only-step`` run."""
    from collections import Counter

    inclusive: Counter[str] = Counter()
    leaf: Counter[str] = Counter()
    total = compile_samples = 0

    def func(frame: str) -> str:  # "f (file.py:12)" -> "f (file.py)"
        name, _, where = frame.partition(" (")
        return f"{name} ({where.rsplit(':', 1)[0]})" if where else name

    with open(path, encoding="utf-8") as fh:
        for line in fh:
            stack, _, count = line.rstrip("\n").rpartition(" ")
            frames = stack.split(";")
            idx = [i for i, f in enumerate(frames) if f.startswith("TeamEnv.step (")]
            if not idx:
                continue
            n = int(count)
            if any("_compile_for_args" in f for f in frames):
                compile_samples += n  # numba loading its cache on the first call
                continue
            total += n
            below = frames[idx[0] + 1:]
            inclusive[func(below[0]) if below else "TeamEnv.step (own lines)"] += n
            leaf[func(frames[-1])] += n
    if not total:
        raise SystemExit(f"no TeamEnv.step samples in {path}")
    print(f"py-spy: {total} samples inside TeamEnv.step (plus {compile_samples} in "
          f"numba's one-time cache load on the first call, left out)\n")
    print("| called directly by step (inclusive) | share of step |")
    print("|---|--:|")
    for name, n in inclusive.most_common(top):
        print(f"| `{name}` | {n / total:.1%} |")
    print("\n| leaf frame (self) | share of step |")
    print("|---|--:|")
    for name, n in leaf.most_common(top):
        print(f"| `{name}` | {n / total:.1%} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--system", choices=sorted(SYSTEMS), default="acts")
    parser.add_argument("--fidelity", choices=["rigid_body", "ideal_thrust"],
                        default="rigid_body")
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--chunk", type=int, default=50)
    parser.add_argument("--top", type=int, default=25)
    parser.add_argument("--no-cprofile", action="store_true", help="skip Part 2")
    parser.add_argument("--only-step", type=int, default=0, metavar="N",
                        help="only run N env steps (a target for py-spy), print nothing")
    parser.add_argument("--summarise-pyspy", metavar="FILE",
                        help="summarise py-spy raw output of an --only-step run")
    parser.add_argument("--save", metavar="DIR",
                        help="also write the tables as DIR/table.json (for the docs)")
    args = parser.parse_args()
    if args.summarise_pyspy:
        summarise_pyspy(args.summarise_pyspy, args.top)
        return
    if args.only_step:
        env = make_env(args.system, args.fidelity)
        action = hover_action(env)
        for _ in range(args.only_step):
            env.step(action)
        return
    print(describe())
    tables = Tables(sys.argv[1:])
    env = make_env(args.system, args.fidelity)
    action = hover_action(env)
    rows = split(env, action, args.steps, args.repeats, args.chunk)
    ref = dict(rows)["env.step (wrapped)"]
    tables.table(f"{args.system}, {env.unwrapped.action_level}, {args.fidelity}, "
                 f"{CONTROL_RATE_HZ:g} Hz (6 substeps), hover; medians of {args.repeats} x "
                 f"{args.steps} calls per stage", ["stage", "µs/call", "share of env.step"])
    for name, us in rows:
        tables.row(name, f"{us:.1f}", f"{us / ref:.0%}")
    d = dict(rows)
    kernel = "StepKernel.run (one compiled call: action map .. reward terms)"
    if kernel in d:
        python = d["env.unwrapped.step"] - d[kernel]
        tables.row("Python in unwrapped.step around the kernel (by difference)",
                   f"{python:.1f}", f"{python / ref:.0%}")
        print("\n(Indented stages are parts of the line above them. The env samples a "
              "constant reference once per episode, so hover's step does not call "
              "trajectory(t).)")
    if not args.no_cprofile:
        profile(env, action, args.steps, args.top, tables)
    env.close()
    tables.save(args.save)


if __name__ == "__main__":
    main()
