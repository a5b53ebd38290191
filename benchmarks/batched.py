"""Batched fast path vs raw multi-threaded MuJoCo, side by side.

For each batch size N, alternates chunks of (a) ``make_vec(..., vectorization_mode=
"vector_entry_point")`` env steps and (b) raw ``mujoco.batch.Batch(model, N,
nthread)`` steps of the same model (``n_substeps`` ``step()`` calls per env step, constant
ctrl, the env's state), and prints medians over the repeats: env steps/s, raw
env-equivalent steps/s, their ratio, and drone-steps/s.

    python benchmarks/batched.py --system acts --sizes 1 8 64 --repeats 7
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numba
import numpy as np
from mujoco.batch import Batch

import multilift  # noqa: F401  (registers the ids)

IDS = {"acts": "multilift/ACTS-v0", "flycrane": "multilift/FlyCrane-v0"}


def hover_action(env) -> np.ndarray:
    """Normalised action holding the static thrusts of the present configuration."""
    st = env.physical_state()
    rot = None
    if env.truth.d == 6:
        from multilift.envs.sim.simulation import quat_to_rot

        rot = quat_to_rot(st["load_quat"])
    u = env.truth.cable_directions(st["quad_pos"], st["load_pos"], rot)
    f = env.truth.thrust_vectors(env.truth.static_tensions(u, rot), u)
    if env.action_level != "thrust_vector":
        return np.zeros(env.action_map.size)
    return env.action_map.to_normalized(f)


def measure(system: str, n: int, fidelity: str, steps: int, repeats: int, nthread: int) -> dict:
    level = "thrust_vector"
    venv = gym.make_vec(IDS[system], num_envs=n, vectorization_mode="vector_entry_point",
                        fidelity=fidelity, action_level=level)
    venv.reset(seed=0)
    first = venv.unwrapped.envs[0]
    actions = np.tile(hover_action(first), (n, 1)).astype(np.float32)
    batch = Batch(first.sim.model, nsim=n, nthread=nthread)
    batch.bind("qpos")[:] = first.sim.data.qpos
    batch.bind("ctrl")[:] = first.sim.data.ctrl
    nsub = first.sim.n_substeps
    for _ in range(10):
        venv.step(actions)
        batch.step()
    env_rates, raw_rates = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            venv.step(actions)
        t1 = time.perf_counter()
        for _ in range(steps * nsub):
            batch.step()
        t2 = time.perf_counter()
        env_rates.append(n * steps / (t1 - t0))
        raw_rates.append(n * steps / (t2 - t1))
    env_rate, raw_rate = statistics.median(env_rates), statistics.median(raw_rates)
    ratios = [e / r for e, r in zip(env_rates, raw_rates, strict=True)]
    return {
        "system": system, "fidelity": fidelity, "N": n, "env_steps_s": env_rate,
        "raw_steps_s": raw_rate, "ratio": statistics.median(ratios),
        "drone_steps_s": env_rate * first.truth.n,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--system", choices=sorted(IDS), default="acts")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 8, 64])
    parser.add_argument("--fidelities", nargs="+", default=["rigid_body", "ideal_thrust"])
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    nthread = numba.config.NUMBA_NUM_THREADS
    print(f"numba threads: {nthread}; raw MuJoCo batch threads: {nthread}")
    print("| system | fidelity | N | env steps/s | raw mj_step batch (env-equiv.)/s | ratio "
          "| drone-steps/s |")
    print("|---|---|---|---|---|---|---|")
    for fid in args.fidelities:
        for n in args.sizes:
            r = measure(args.system, n, fid, args.steps, args.repeats, nthread)
            print(f"| {r['system']} | {fid} | {n} | {r['env_steps_s']:.0f} | "
                  f"{r['raw_steps_s']:.0f} | {r['ratio']:.2f} | {r['drone_steps_s']:.0f} |")


if __name__ == "__main__":
    main()
