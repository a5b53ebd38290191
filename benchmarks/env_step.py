"""Env steps per second of ACTS-v1, FlyCrane-v1 and FPR-v1 beside raw MuJoCo on the same model.

For each system, fidelity (``rigid_body``, ``ideal_thrust``) and capacity-margin setting
(``compute_capacity_margin``: gamma computed inside the compiled step, in ``info``),
at 100 Hz control (6 physics substeps at 600 Hz) with a fixed hover action, this times

- ``env``: ``env.step(action)`` of ``gymnasium.make("multilift/<System>-v1", ...)``,
  wrappers included, as users get it;
- ``raw``: ``mujoco.mj_step(model, data, nstep=6)`` on a separate ``MjData`` of the same
  ``MjModel`` holding the same state and a constant ``ctrl`` (the actuator values the
  env's onboard loop produced): the floor the env's per-step cost is measured against.

Hover actions: ACTS-v1 at ``thrust_vector`` holds the static thrusts of the home
configuration (normalised); FlyCrane-v1 at its default ``velocity`` level holds a zero
reference velocity (the onboard loop u = k_R (0 - v) plus the momentum observer then
hold the team still); FPR-v1 at ``thrust_vector`` holds its trim (zero action: the
thrusts J^-T g of the home configuration). The FPR has no cables, so no capacity-margin
rows.

With both capacity-margin settings asked for (the default), the margin-off env, the
margin-on env and the raw copy are interleaved in the same chunks (:func:`bench_pair`),
so the side-by-side table compares steps taken at the same moment. Otherwise the two are
interleaved in chunks: before each chunk the raw copy takes the env's
present state (``mj_copyData``, not timed), then the env runs ``--chunk`` steps, then the
raw copy runs the same number. So both step the same states of the same model with the
same number of substeps on the same machine at the same moment. Each repeat runs
``--steps`` steps of each; the table gives medians over ``--repeats`` (ratios are the
median of the per-repeat ratios). Episodes are made long enough never to end during a
repeat; an episode that crashes anyway aborts the run.

A second table does the same for batches of N copies: ``gymnasium.make_vec(...,
vectorization_mode="vector_entry_point")`` (the compiled multi-threaded fast path)
against ``mujoco.batch.Batch(model, N, nthread, persistent=True).step(nstep=6)`` (C
threads, same thread count), the batch taking every copy's ``qpos``, ``qvel``, ``ctrl``,
``qacc_warmstart`` and ``time`` before each chunk (untimed), copy-steps/s = N x calls/s.

A third table (``--backend-sizes``) puts the backends' batches side by side:
``make_vec(..., fidelity=F)`` for the analytic taut-cable backend and the MuJoCo
fidelities at each N, interleaved repeat by repeat, in env (copy) steps/s, drone-steps/s
and simulated seconds per wall second (copy-steps/s x the 10 ms control period). MuJoCo
batches are timed up to ``--mujoco-max-n`` copies (each copy is an MjModel and an MjData
with a 1 MiB arena: 8,192 of them hold about 9 GB).

Usage::

    python benchmarks/env_step.py [--systems acts flycrane fpr] [--steps 2000] [--repeats 5]
        [--chunk 50] [--margin off on] [--batch-sizes 8 64]
        [--backend-sizes 64 1024 8192 16384] [--mujoco-max-n 1024] [--save DIR]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time

import gymnasium as gym
import mujoco
import numba
import numpy as np
from mujoco.batch import Batch

import multilift
from multilift.envs.core.system_spec import SYSTEM_SPECS

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402
from _tables import Tables  # noqa: E402

CONTROL_RATE_HZ = 100.0
LONG_HOVER = {"base": "hover", "task": {"kind": "hover", "duration_s": 1.0e6}}
SYSTEMS = {
    "acts": ("multilift/ACTS-v1", "thrust_vector"),
    "flycrane": ("multilift/FlyCrane-v1", "velocity"),
    "fpr": ("multilift/FPR-v1", "thrust_vector"),
}
#: Systems without a capacity margin (no cables), from their specs' capabilities.
NO_MARGIN = {key for key in SYSTEMS if not SYSTEM_SPECS[key].capabilities.capacity_margin}


def hover_action(env: gym.Env) -> np.ndarray:
    """Normalised action that holds the home configuration.

    ``thrust_vector``: the static thrusts of the home configuration; ``velocity`` and
    ``acceleration``: zeros (the onboard loop and observer hold the hover).
    """
    u = env.unwrapped
    if u.action_level in ("velocity", "acceleration") or u.truth.m == 0:
        return np.zeros(u.action_map.size, dtype=np.float32)  # (no cables: the trim)
    if u.action_level != "thrust_vector":
        raise ValueError(f"no hover action for action_level={u.action_level!r}")
    from multilift.envs.models.rotations import quats_to_rots

    quad_pos, load_pos, load_quat = u._positions_from_coordinates(u.home, u.config)
    rot = quats_to_rots(load_quat) if u.truth.d == 6 else None
    dirs = u.truth.cable_directions(quad_pos, load_pos, rot)
    thrust = u.truth.thrust_vectors(u.truth.static_tensions(dirs, rot), dirs)
    return u.action_map.to_normalized(thrust).astype(np.float32)


def time_repeat(
    env: gym.Env, raw: mujoco.MjData, action: np.ndarray, steps: int, chunk: int
) -> tuple[float, float]:
    """Seconds spent in ``steps`` env steps and in ``steps`` raw n-substep calls."""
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
            _, _, terminated, truncated, _ = env.step(action)
        t1 = time.perf_counter()
        for _ in range(k):
            mujoco.mj_step(model, raw, nstep=nsub)
        t2 = time.perf_counter()
        if terminated or truncated:
            raise RuntimeError(f"episode ended during the benchmark at t={u.data.time:.2f} s")
        env_s += t1 - t0
        raw_s += t2 - t1
        done += k
    return env_s, raw_s


def bench(
    system: str, fidelity: str, capacity_margin: bool, steps: int, repeats: int, chunk: int
) -> dict[str, float]:
    env_id, level = SYSTEMS[system]
    env = gym.make(
        env_id,
        fidelity=fidelity,
        action_level=level,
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
        "level": level,
        "env": env_rate,
        "raw": statistics.median(raw_rates),
        "ratio": statistics.median(ratios),
        "drones": env_rate * u.truth.n,
        "us": 1e6 / env_rate,
        "spread": (max(env_rates) - min(env_rates)) / env_rate,
    }


def bench_pair(system: str, fidelity: str, steps: int, repeats: int, chunk: int
               ) -> dict[str, dict[str, float]]:
    """Margin off and on side by side: per chunk, the off env, the on env, then raw.

    The raw copy takes the off env's state before each chunk; both envs hover from the
    same seed, so the three step the same states at the same moment (what a shared,
    loaded machine needs for ratios to mean something).
    """
    env_id, level = SYSTEMS[system]
    envs = {m: gym.make(env_id, fidelity=fidelity, action_level=level,
                        control_rate_hz=CONTROL_RATE_HZ, scenario=LONG_HOVER,
                        compute_capacity_margin=m == "on") for m in ("off", "on")}
    u = envs["off"].unwrapped
    action = hover_action(envs["off"])
    raw = mujoco.MjData(u.model)
    times: dict[str, list[float]] = {"off": [], "on": [], "raw": []}
    for rep in range(repeats + 1):  # the first pass is a warm-up
        for env in envs.values():
            env.reset(seed=0)
            env.step(action)
        spent = dict.fromkeys(times, 0.0)
        done = 0
        while done < steps:
            k = min(chunk, steps - done)
            mujoco.mj_copyData(raw, u.model, u.data)
            for m, env in envs.items():
                t0 = time.perf_counter()
                for _ in range(k):
                    _, _, terminated, truncated, _ = env.step(action)
                spent[m] += time.perf_counter() - t0
                if terminated or truncated:
                    raise RuntimeError(f"episode ended during the benchmark ({system}, {m})")
            t0 = time.perf_counter()
            for _ in range(k):
                mujoco.mj_step(u.model, raw, nstep=u.sim.n_substeps)
            spent["raw"] += time.perf_counter() - t0
            done += k
        if rep:
            for key in times:
                times[key].append(spent[key])
    out = {}
    for m in ("off", "on"):
        rates = [steps / t for t in times[m]]
        env_rate = statistics.median(rates)
        out[m] = {"level": level, "env": env_rate,
                  "raw": statistics.median([steps / t for t in times["raw"]]),
                  "ratio": statistics.median([r / e for r, e in zip(times["raw"], times[m],
                                                                       strict=True)]),
                  "drones": env_rate * u.truth.n, "us": 1e6 / env_rate,
                  "spread": (max(rates) - min(rates)) / env_rate}
    for env in envs.values():
        env.close()
    return out


SYNC_FIELDS = ("qpos", "qvel", "ctrl", "qacc_warmstart", "time")


def bench_batch(system: str, fidelity: str, nbatch: int, steps: int, repeats: int,
                chunk: int, nthread: int) -> dict[str, float]:
    """make_vec vector_entry_point vs mujoco.batch.Batch, state-synced per chunk."""
    env_id, level = SYSTEMS[system]
    venv = gym.make_vec(env_id, num_envs=nbatch, vectorization_mode="vector_entry_point",
                        fidelity=fidelity, action_level=level,
                        control_rate_hz=CONTROL_RATE_HZ, scenario=LONG_HOVER)
    copies = [e.unwrapped for e in venv.unwrapped.envs]
    first = copies[0]
    nsub = first.sim.n_substeps
    actions = np.tile(hover_action(first), (nbatch, 1))
    batch = Batch(first.model, nsim=nbatch, nthread=nthread, persistent=True)
    bound = {f: batch.bind(f) for f in SYNC_FIELDS}
    env_rates, raw_rates, ratios = [], [], []
    for rep in range(repeats + 1):  # the first pass is a warm-up
        venv.reset(seed=0)
        venv.step(actions)
        env_s = raw_s = 0.0
        done = 0
        while done < steps:
            k = min(chunk, steps - done)
            for f, arr in bound.items():
                arr[:] = np.stack([np.atleast_1d(getattr(c.data, f)) for c in copies]
                                  ).reshape(arr.shape)
            t0 = time.perf_counter()
            for _ in range(k):
                _, _, terminated, truncated, _ = venv.step(actions)
            t1 = time.perf_counter()
            for _ in range(k):
                batch.step(nstep=nsub)
            t2 = time.perf_counter()
            if np.any(terminated) or np.any(truncated):
                raise RuntimeError(f"a copy's episode ended during the benchmark ({system})")
            env_s += t1 - t0
            raw_s += t2 - t1
            done += k
        if rep:
            env_rates.append(nbatch * steps / env_s)
            raw_rates.append(nbatch * steps / raw_s)
            ratios.append(raw_s / env_s)
    venv.close()
    env_rate = statistics.median(env_rates)
    return {"level": level, "env": env_rate, "raw": statistics.median(raw_rates),
            "ratio": statistics.median(ratios), "drones": env_rate * first.truth.n,
            "us": 1e6 / env_rate}


def bench_backends(system: str, sizes: list[int], fidelities: list[str], mujoco_max_n: int,
                   repeats: int, copy_steps: int) -> dict[tuple[str, int], dict[str, float]]:
    """Batches of each fidelity at each N, hovering, interleaved repeat by repeat.

    Each timing runs ``copy_steps / N`` (at least 20) vector steps after a warm-up.
    """
    env_id, level = SYSTEMS[system]
    venvs = {}
    for n in sizes:
        for fidelity in fidelities:
            if fidelity != "analytic" and n > mujoco_max_n:
                continue
            venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                                fidelity=fidelity, action_level=level,
                                control_rate_hz=CONTROL_RATE_HZ, scenario=LONG_HOVER)
            first = venv.unwrapped.envs[0]
            actions = np.tile(hover_action(first), (n, 1))
            venv.reset(seed=0)
            for _ in range(10):
                venv.step(actions)
            venvs[(fidelity, n)] = (venv, actions, first)
    rates: dict[tuple[str, int], list[float]] = {key: [] for key in venvs}
    for _ in range(repeats):
        for (fidelity, n), (venv, actions, _) in venvs.items():
            steps = max(copy_steps // n, 20)
            t0 = time.perf_counter()
            for _ in range(steps):
                _, _, terminated, truncated, _ = venv.step(actions)
            rates[(fidelity, n)].append(n * steps / (time.perf_counter() - t0))
            if np.any(terminated) or np.any(truncated):
                raise RuntimeError(f"a copy's episode ended during the benchmark ({system})")
    out = {}
    for key, (venv, _, first) in venvs.items():
        rate = statistics.median(rates[key])
        out[key] = {"env": rate, "drones": rate * first.truth.n, "sim": rate * first.dt}
        venv.close()
    return out


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--systems", nargs="+", choices=sorted(SYSTEMS),
                        default=["acts", "flycrane", "fpr"])
    parser.add_argument("--fidelities", nargs="*", choices=["rigid_body", "ideal_thrust"],
                        default=["rigid_body", "ideal_thrust"],
                        help="MuJoCo fidelities of the env/raw tables")
    parser.add_argument("--margin", nargs="+", choices=["off", "on"], default=["off", "on"],
                        help="compute_capacity_margin settings to time")
    parser.add_argument("--steps", type=int, default=2000, help="env steps per repeat")
    parser.add_argument("--repeats", type=int, default=5, help="repeats (median reported)")
    parser.add_argument(
        "--chunk", type=int, default=50, help="env steps between re-syncs of the raw copy's state"
    )
    parser.add_argument("--batch-sizes", type=int, nargs="*", default=[8, 64],
                        help="batch sizes of the second table (none: skip it)")
    parser.add_argument("--batch-steps", type=int, default=400,
                        help="vector-env steps per repeat for N = 8 (scaled down as 8/N)")
    parser.add_argument("--backend-sizes", type=int, nargs="*", default=[],
                        help="batch sizes of the backends table (none: skip it)")
    parser.add_argument("--backend-fidelities", nargs="+",
                        default=["analytic", "rigid_body", "ideal_thrust"])
    parser.add_argument("--mujoco-max-n", type=int, default=1024,
                        help="largest MuJoCo batch of the backends table")
    parser.add_argument("--backend-copy-steps", type=int, default=400_000,
                        help="copy-steps per timing of the backends table")
    parser.add_argument("--save", metavar="DIR",
                        help="also write the tables as DIR/table.json (for the docs)")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeats < 1 or args.chunk < 1:
        parser.error("--steps, --repeats and --chunk must be positive")

    print(describe())
    print(
        f"multilift {multilift.__version__}, mujoco {mujoco.__version__}, "
        f"python {platform.python_version()}, {platform.machine()}"
    )
    tables = Tables(argv)
    if args.fidelities:
        print_env_raw(args, tables)
    if args.backend_sizes:
        print_backends(args, tables)
    if args.batch_sizes:
        print_batches(args, tables)
    tables.save(args.save)


def print_env_raw(args: argparse.Namespace, tables: Tables) -> None:
    """The single-env tables: env steps against raw ``mj_step`` (and the margin's cost)."""
    tables.table(f"Single env against raw mj_step: {CONTROL_RATE_HZ:g} Hz control (6 substeps "
                 f"at 600 Hz), fixed hover action; medians of {args.repeats} x {args.steps} "
                 f"steps, interleaved in chunks of {args.chunk}",
                 ["system", "level", "fidelity", "capacity margin", "env steps/s", "µs/step",
                  "raw mj_step(nstep=6)/s", "env/raw", "drone-steps/s", "spread"])
    results: dict[tuple[str, str, str], dict[str, float]] = {}
    for system in args.systems:
        margins = [m for m in args.margin if system not in NO_MARGIN or m == "off"]
        for fidelity in args.fidelities:
            pair = (bench_pair(system, fidelity, args.steps, args.repeats, args.chunk)
                    if {"off", "on"} <= set(margins) else {})
            for margin in margins:
                r = pair.get(margin) or bench(system, fidelity, margin == "on", args.steps,
                                              args.repeats, args.chunk)
                results[(system, fidelity, margin)] = r
                tables.row(system, r["level"], fidelity, margin, f"{r['env']:.0f}",
                           f"{r['us']:.0f}", f"{r['raw']:.0f}", f"{r['ratio']:.3f}",
                           f"{r['drones']:.0f}", f"{r['spread']:.1%}")
    print(
        "\nenv/raw: time of the raw MuJoCo steps over time of the env steps (1 = no "
        "overhead).\nspread: (max - min) / median of the env rate over the repeats.\n"
        "drone-steps/s: env steps/s x 3 quadrotors."
    )
    if {"off", "on"} <= set(args.margin):
        tables.table("Capacity margin off and on (medians of the rows above; each env/raw "
                     "against the raw steps timed beside it)",
                     ["system", "fidelity", "env/raw, margin off", "env/raw, margin on",
                      "µs/step off", "µs/step on", "cost of gamma, µs/step"])
        for system in (s for s in args.systems if s not in NO_MARGIN):
            for fidelity in args.fidelities:
                off, on = results[(system, fidelity, "off")], results[(system, fidelity, "on")]
                tables.row(system, fidelity, f"{off['ratio']:.3f}", f"{on['ratio']:.3f}",
                           f"{off['us']:.0f}", f"{on['us']:.0f}", f"{on['us'] - off['us']:+.0f}")


def print_batches(args: argparse.Namespace, tables: Tables) -> None:
    """The batch table: the compiled vector env against ``mujoco.batch.Batch``."""
    nthread = numba.config.NUMBA_NUM_THREADS
    tables.table(f"Batched: make_vec(vector_entry_point) vs mujoco.batch.Batch, {nthread} "
                 f"threads each (numba layer {numba.config.THREADING_LAYER}, OMP_WAIT_POLICY="
                 f"{os.environ.get('OMP_WAIT_POLICY', 'unset')}); medians of {args.repeats}",
                 ["system", "level", "fidelity", "N", "env copy-steps/s", "µs/copy-step",
                  "raw Batch copy-steps/s", "env/raw", "drone-steps/s"])
    for system in args.systems:
        for fidelity in args.fidelities:
            for nbatch in args.batch_sizes:
                steps = max(args.batch_steps * 8 // max(nbatch, 8), 20)
                if system == "flycrane":
                    steps = max(steps // 4, 10)
                r = bench_batch(system, fidelity, nbatch, steps, args.repeats,
                                min(args.chunk, steps), nthread)
                tables.row(system, r["level"], fidelity, str(nbatch), f"{r['env']:.0f}",
                           f"{r['us']:.1f}", f"{r['raw']:.0f}", f"{r['ratio']:.3f}",
                           f"{r['drones']:.0f}")


def print_backends(args: argparse.Namespace, tables: Tables) -> None:
    """The backends table: analytic beside MuJoCo batches, same N, same hover."""
    tables.table(f"Backends side by side: make_vec(vector_entry_point), numba "
                 f"{numba.config.NUMBA_NUM_THREADS} threads; medians of {args.repeats}",
                 ["system", "fidelity", "N", "env (copy) steps/s", "drone-steps/s",
                  "simulated s per wall s", "/ rigid_body at N"])
    for system in (s for s in args.systems if s not in NO_MARGIN):  # cable systems
        r = bench_backends(system, args.backend_sizes, args.backend_fidelities,
                           args.mujoco_max_n, args.repeats, args.backend_copy_steps)
        for (fidelity, n), row in r.items():
            base = r.get(("rigid_body", n))
            ratio = f"{row['sim'] / base['sim']:.1f}" if base else "-"
            tables.row(system, fidelity, f"{n:,}", f"{row['env']:,.0f}",
                       f"{row['drones']:,.0f}", f"{row['sim']:,.0f}", ratio)


if __name__ == "__main__":
    main(sys.argv[1:])
