"""Env steps per second of ACTS-v0 beside the raw cost of the same MuJoCo steps.

For each fidelity (``rigid_body``, ``ideal_thrust``) at the ``thrust_vector`` level,
100 Hz control (6 physics substeps at 600 Hz) and a fixed hover action (the static
thrusts of the home configuration), this times

- ``env``: ``env.step(action)`` of ``gymnasium.make("multilift/ACTS-v0", ...)``, wrappers
  included, as users get it;
- ``raw``: ``mujoco.mj_step(model, data, nstep=6)`` on a separate ``MjData`` of the same
  model holding the same state and a constant ``ctrl`` (the actuator values the env's
  onboard loop produced): the floor the env's per-step cost is measured against.

The two are interleaved in chunks: before each chunk the raw copy takes the env's
present state (``mj_copyData``, not timed), then the env runs ``--chunk`` steps, then the
raw copy runs the same number. So both step the same states on the same machine at the
same moment. Each repeat runs ``--steps`` steps of each; the table gives medians over
``--repeats``. Episodes are made long enough never to end during a repeat.

Usage::

    python benchmarks/env_step.py [--steps 2000] [--repeats 5] [--chunk 50]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import gymnasium as gym
import mujoco
import numpy as np

import multilift

CONTROL_RATE_HZ = 100.0
LONG_HOVER = {"base": "hover", "task": {"kind": "hover", "duration_s": 1.0e6}}


def hover_action(env: gym.Env) -> np.ndarray:
    """Normalised thrust_vector action of the static thrusts at the home configuration."""
    u = env.unwrapped
    quad_pos, load_pos, _ = u._positions_from_coordinates(u.home, u.config)
    dirs = u.truth.cable_directions(quad_pos, load_pos)
    thrust = u.truth.thrust_vectors(u.truth.static_tensions(dirs), dirs)
    return u.action_map.to_normalized(thrust).astype(np.float32)


def time_repeat(
    env: gym.Env, raw: mujoco.MjData, action: np.ndarray, steps: int, chunk: int
) -> tuple[float, float]:
    """Seconds spent in ``steps`` env steps and in ``steps`` raw 6-substep calls."""
    u = env.unwrapped
    model, nsub = u.model, u.sim.n_substeps
    env.reset(seed=0)
    env.step(action)  # the onboard loop fills ctrl once
    env_s = raw_s = 0.0
    done = 0
    while done < steps:
        k = min(chunk, steps - done)
        mujoco.mj_copyData(raw, model, u.data)
        t0 = time.perf_counter()
        for _ in range(k):
            env.step(action)
        t1 = time.perf_counter()
        for _ in range(k):
            mujoco.mj_step(model, raw, nstep=nsub)
        t2 = time.perf_counter()
        env_s += t1 - t0
        raw_s += t2 - t1
        done += k
    return env_s, raw_s


def bench(
    fidelity: str, capacity_margin: bool, steps: int, repeats: int, chunk: int
) -> dict[str, float]:
    env = gym.make(
        "multilift/ACTS-v0",
        fidelity=fidelity,
        action_level="thrust_vector",
        control_rate_hz=CONTROL_RATE_HZ,
        scenario=LONG_HOVER,
        compute_capacity_margin=capacity_margin,
    )
    u = env.unwrapped
    assert u.sim.n_substeps == 6
    action = hover_action(env)
    raw = mujoco.MjData(u.model)
    time_repeat(env, raw, action, min(steps, 200), chunk)  # warm-up (JIT, caches)
    env_rates, raw_rates, ratios = [], [], []
    for _ in range(repeats):
        env_s, raw_s = time_repeat(env, raw, action, steps, chunk)
        env_rates.append(steps / env_s)
        raw_rates.append(steps / raw_s)
        ratios.append(raw_s / env_s)
    env.close()
    env_rate = statistics.median(env_rates)
    return {
        "env": env_rate,
        "raw": statistics.median(raw_rates),
        "ratio": statistics.median(ratios),
        "drones": env_rate * u.truth.n,
        "spread": (max(env_rates) - min(env_rates)) / env_rate,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--steps", type=int, default=2000, help="env steps per repeat")
    parser.add_argument("--repeats", type=int, default=5, help="repeats (median reported)")
    parser.add_argument(
        "--chunk", type=int, default=50, help="env steps between re-syncs of the raw copy's state"
    )
    args = parser.parse_args()
    if args.steps < 1 or args.repeats < 1 or args.chunk < 1:
        parser.error("--steps, --repeats and --chunk must be positive")

    print(
        f"multilift {multilift.__version__}, mujoco {mujoco.__version__}, "
        f"python {platform.python_version()}, {platform.machine()}"
    )
    print(
        f"ACTS-v0, thrust_vector, {CONTROL_RATE_HZ:g} Hz (6 substeps), fixed hover action; "
        f"medians of {args.repeats} x {args.steps} steps\n"
    )
    header = (
        f"| {'fidelity':<12} | {'capacity margin':<15} | {'env steps/s':>11} | "
        f"{'raw mj_step(nstep=6)/s':>22} | {'env/raw':>7} | {'drone-steps/s':>13} | "
        f"{'spread':>6} |"
    )
    print(header)
    print("|" + "|".join("-" * (len(c)) for c in header.split("|")[1:-1]) + "|")
    for fidelity in ("rigid_body", "ideal_thrust"):
        for margin in (False, True):
            r = bench(fidelity, margin, args.steps, args.repeats, args.chunk)
            print(
                f"| {fidelity:<12} | {'on' if margin else 'off':<15} | {r['env']:>11.0f} | "
                f"{r['raw']:>22.0f} | {r['ratio']:>7.3f} | {r['drones']:>13.0f} | "
                f"{r['spread']:>6.1%} |",
                flush=True,
            )
    print(
        "\nenv/raw: time of the raw MuJoCo steps over time of the env steps (1 = no "
        "overhead).\nspread: (max - min) / median of the env rate over the repeats."
    )


if __name__ == "__main__":
    main()
