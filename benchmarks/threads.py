"""The batched fast path under a competing process: numba threading settings compared.

On a shared 2-core machine another busy process often holds one core. This script
measures the ACTS-v0 ``vector_entry_point`` env (one numba ``prange`` kernel per step,
:func:`multilift.envs.core.step_kernel.step_copies_parallel`) and, for reference, raw
``mujoco.batch.Batch.step(nstep=6)`` on the same model, each in a fresh subprocess per
threading setting (the settings are read when the threading library loads):

- ``multilift default``: numba's default layer (OpenMP here) with ``GOMP_SPINCOUNT=10000``,
  which ``multilift.envs.sim`` sets unless the user did (workers spin briefly, then sleep);
- ``GOMP_SPINCOUNT=300000``: libgomp's own default (long spin after each region);
- ``OMP_WAIT_POLICY=passive``: idle OpenMP workers sleep instead of spinning;
- ``NUMBA_THREADING_LAYER=workqueue``: numba's own simple thread pool;
- ``NUMBA_NUM_THREADS=1``: one thread (the prange runs serially).

Each setting runs twice: ``quiet`` (whatever else the machine is doing) and ``burner``
(this script starts ``--burners`` single-threaded busy loops, each bounded to
``--burn-s`` seconds, that compete for the cores; 2 reproduces what was seen here when
two other sessions' test runs shared the machine). Within a subprocess the vector env
and the raw batch alternate in blocks; the table gives median copy-steps/s over
``--repeats`` blocks and the median and 90th percentile wall time of one
``venv.step`` call (a stalled parallel region shows in the tail).

Usage::

    python benchmarks/threads.py [--sizes 8 64] [--repeats 7] [--burn-s 60]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

SETTINGS = {
    "multilift default": {},
    "GOMP_SPINCOUNT=300000": {"GOMP_SPINCOUNT": "300000"},
    "OMP_WAIT_POLICY=passive": {"OMP_WAIT_POLICY": "passive"},
    "NUMBA_THREADING_LAYER=workqueue": {"NUMBA_THREADING_LAYER": "workqueue"},
    "NUMBA_NUM_THREADS=1": {"NUMBA_NUM_THREADS": "1"},
}

BURNER = "import time\nt = time.time()\nwhile time.time() - t < {s}:\n    pass\n"


def child(sizes: list[int], repeats: int) -> None:
    """Measure in this process (env vars already set by the parent); print JSON."""
    import gymnasium as gym
    import numba
    import numpy as np
    from mujoco.batch import Batch

    import multilift  # noqa: F401

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from env_step import LONG_HOVER, hover_action

    out = {}
    for n in sizes:
        venv = gym.make_vec("multilift/ACTS-v0", num_envs=n,
                            vectorization_mode="vector_entry_point", scenario=LONG_HOVER)
        venv.reset(seed=0)
        first = venv.unwrapped.envs[0]
        actions = np.tile(hover_action(first), (n, 1))
        batch = Batch(first.model, nsim=n, nthread=numba.config.NUMBA_NUM_THREADS,
                      persistent=True)
        for f in ("qpos", "qvel", "ctrl"):
            batch.bind(f)[:] = np.stack([getattr(e.unwrapped.data, f) for e in
                                         venv.unwrapped.envs])
        for _ in range(20):
            venv.step(actions)
            batch.step(nstep=6)
        calls = max(1600 // n, 10)
        env_rates, raw_rates, call_us = [], [], []
        for _ in range(repeats):
            venv.reset(seed=0)
            t0 = time.perf_counter()
            for _ in range(calls):
                c0 = time.perf_counter()
                venv.step(actions)
                call_us.append(1e6 * (time.perf_counter() - c0))
            t1 = time.perf_counter()
            for _ in range(calls):
                batch.step(nstep=6)
            t2 = time.perf_counter()
            env_rates.append(n * calls / (t1 - t0))
            raw_rates.append(n * calls / (t2 - t1))
        venv.close()
        out[n] = {"env": statistics.median(env_rates), "raw": statistics.median(raw_rates),
                  "call_us": statistics.median(call_us),
                  "p90_us": float(np.percentile(call_us, 90))}
    print(json.dumps({"layer": numba.threading_layer(),
                      "threads": numba.config.NUMBA_NUM_THREADS, "sizes": out}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[8, 64])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--burn-s", type=float, default=60.0,
                        help="upper bound on each burner's life (s)")
    parser.add_argument("--burners", type=int, default=2, help="competing busy loops")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.sizes, args.repeats)
        return
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from _machine import describe

    print(describe())
    rows = []
    print(f"burner rows: {args.burners} competing busy loop(s) on {os.cpu_count()} CPUs")
    for load in ("quiet", "burner"):
        for name, extra in SETTINGS.items():
            burners = []
            if load == "burner":
                burners = [subprocess.Popen([sys.executable, "-c", BURNER.format(s=args.burn_s)])
                           for _ in range(args.burners)]
            try:
                env = {k: v for k, v in os.environ.items()
                       if k not in ("GOMP_SPINCOUNT", "OMP_WAIT_POLICY")} | extra
                res = subprocess.run(
                    [sys.executable, os.path.abspath(__file__), "--child", "--repeats",
                     str(args.repeats), "--sizes", *map(str, args.sizes)],
                    env=env, capture_output=True, text=True, timeout=600, check=True,
                )
            finally:
                for burner in burners:
                    burner.kill()
                    burner.wait()
            data = json.loads(res.stdout.strip().splitlines()[-1])
            for n, r in data["sizes"].items():
                rows.append((load, name, data["layer"], data["threads"], int(n), r))
                print(f"  done: {load}, {name}, N={n}", file=sys.stderr, flush=True)
    print("\n| load | setting | layer | threads | N | vector env copy-steps/s | "
          "median µs per venv.step | p90 µs per venv.step | raw Batch copy-steps/s | env/raw |")
    print("|---|---|---|--:|--:|--:|--:|--:|--:|--:|")
    for load, name, layer, threads, n, r in rows:
        print(f"| {load} | {name} | {layer} | {threads} | {n} | {r['env']:,.0f} | "
              f"{r['call_us']:,.0f} | {r['p90_us']:,.0f} | {r['raw']:,.0f} | "
              f"{r['env'] / r['raw']:.2f} |")


if __name__ == "__main__":
    main()
