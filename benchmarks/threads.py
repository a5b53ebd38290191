"""The batched path under competing processes: threading choices compared.

On a shared 2-core machine other busy processes often hold the cores. This script
measures the ACTS-v1 ``vector_entry_point`` env (N copies, one compiled call per step,
:mod:`multilift.envs.core.batch_threads`) beside the single env (``gymnasium.make``, one
copy) in the same process, in a fresh subprocess per setting (threading settings are
read when the threading library loads):

- ``auto`` (multilift's default): per call the serial or the parallel compiled step,
  whichever has been faster lately (both timed, the other retried every 32 calls), with
  dynamic scheduling (1 copy per chunk) in parallel regions;
- ``auto, workqueue``: the same on numba's own thread pool (``NUMBA_THREADING_LAYER``);
- ``parallel, static``: always the numba ``prange`` with numba's static split (the
  default before ``auto``); OpenMP with ``GOMP_SPINCOUNT=10000`` (``multilift.envs.sim``);
- ``parallel, dynamic``: always the ``prange``, 1 copy per chunk;
- ``parallel, workqueue``: the same on numba's own thread pool;
- ``parallel, OMP passive``: idle OpenMP workers sleep at once;
- ``serial``: the copies one after the other in the calling thread.

Each setting runs beside 0, 1 and 2 (``--burners``) competing single-threaded busy loops,
each bounded to ``--burn-s`` seconds. Within a subprocess the vector env and the single
env alternate in blocks; the table gives median env-steps/s over ``--repeats`` blocks,
the median and 90th percentile wall time of one ``venv.step`` call (a stalled parallel
region shows in the tail), the share of calls that ran parallel, the batch over the
single env, and the batch over the best no-burner batch rate of the run. Background load
the script does not control adds to every row: the 1-minute load average is printed per
row.

Usage::

    python benchmarks/threads.py [--sizes 64] [--repeats 5] [--burners 0 1 2]
        [--settings auto serial ...]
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
    "auto": {},
    "auto, workqueue": {"NUMBA_THREADING_LAYER": "workqueue"},
    "parallel, static": {"MULTILIFT_BATCH_THREADS": "parallel", "MULTILIFT_BATCH_CHUNK": "0"},
    "parallel, dynamic": {"MULTILIFT_BATCH_THREADS": "parallel"},
    "parallel, workqueue": {"MULTILIFT_BATCH_THREADS": "parallel",
                            "NUMBA_THREADING_LAYER": "workqueue"},
    "parallel, OMP passive": {"MULTILIFT_BATCH_THREADS": "parallel", "OMP_WAIT_POLICY": "passive"},
    "serial": {"MULTILIFT_BATCH_THREADS": "serial"},
}
#: Variables a setting controls: removed from the parent's environment first.
CONTROLLED = ("GOMP_SPINCOUNT", "OMP_WAIT_POLICY", "NUMBA_THREADING_LAYER",
              "MULTILIFT_BATCH_THREADS", "MULTILIFT_BATCH_CHUNK")

BURNER = "import time\nt = time.time()\nwhile time.time() - t < {s}:\n    pass\n"


def child(sizes: list[int], repeats: int) -> None:
    """Measure in this process (env vars already set by the parent); print JSON."""
    import gymnasium as gym
    import numba
    import numpy as np

    import multilift  # noqa: F401

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from env_step import LONG_HOVER, hover_action

    single = gym.make("multilift/ACTS-v1", scenario=LONG_HOVER)
    single.reset(seed=0)
    action = hover_action(single)
    out = {}
    for n in sizes:
        venv = gym.make_vec("multilift/ACTS-v1", num_envs=n,
                            vectorization_mode="vector_entry_point", scenario=LONG_HOVER)
        venv.reset(seed=0)
        actions = np.tile(action, (n, 1))
        for _ in range(10):
            venv.step(actions)
            single.step(action)
        calls = max(1600 // n, 10)
        env_rates, single_rates, call_us = [], [], []
        for _ in range(repeats):
            venv.reset(seed=0)
            single.reset(seed=0)
            t0 = time.perf_counter()
            for _ in range(calls):
                c0 = time.perf_counter()
                venv.step(actions)
                call_us.append(1e6 * (time.perf_counter() - c0))
            t1 = time.perf_counter()
            for _ in range(400):
                single.step(action)
            t2 = time.perf_counter()
            env_rates.append(n * calls / (t1 - t0))
            single_rates.append(400 / (t2 - t1))
        sched = venv.unwrapped._kernel.scheduler
        venv.close()
        out[n] = {"env": statistics.median(env_rates), "single": statistics.median(single_rates),
                  "call_us": statistics.median(call_us),
                  "p90_us": float(np.percentile(call_us, 90)),
                  "parallel_share": sched.calls[1] / max(1, sum(sched.calls))}
    try:
        layer = numba.threading_layer()
    except ValueError:  # no parallel region ran (serial)
        layer = "none"
    print(json.dumps({"layer": layer,
                      "threads": numba.config.NUMBA_NUM_THREADS, "sizes": out}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[64])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--burn-s", type=float, default=120.0,
                        help="upper bound on each burner's life (s)")
    parser.add_argument("--burners", type=int, nargs="+", default=[0, 1, 2],
                        help="numbers of competing busy loops to run beside each setting")
    parser.add_argument("--settings", nargs="+", choices=list(SETTINGS), default=list(SETTINGS))
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.sizes, args.repeats)
        return
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from _machine import describe

    print(describe())
    print(f"{os.cpu_count()} CPUs; burners: competing single-threaded busy loops\n")
    base_env = {k: v for k, v in os.environ.items() if k not in CONTROLLED}
    rows = []
    for burners in args.burners:
        for name in args.settings:
            procs = [subprocess.Popen([sys.executable, "-c", BURNER.format(s=args.burn_s)])
                     for _ in range(burners)]
            try:
                res = subprocess.run(
                    [sys.executable, os.path.abspath(__file__), "--child", "--repeats",
                     str(args.repeats), "--sizes", *map(str, args.sizes)],
                    env=base_env | SETTINGS[name], capture_output=True, text=True,
                    timeout=900, check=True,
                )
            finally:
                for proc in procs:
                    proc.kill()
                    proc.wait()
            load = os.getloadavg()[0]
            data = json.loads(res.stdout.strip().splitlines()[-1])
            for n, r in data["sizes"].items():
                rows.append((burners, name, data["layer"], data["threads"], int(n), r, load))
                print(f"  done: {burners} burner(s), {name}, N={n}", file=sys.stderr, flush=True)
    quiet = {n: max((r["env"] for b, _, _, _, nn, r, _ in rows if b == 0 and nn == n),
                    default=float("nan")) for n in args.sizes}
    print("| burners | setting | layer | threads | N | batch env-steps/s | median µs per "
          "venv.step | p90 µs | parallel calls | single env steps/s | batch/single "
          "| batch/best quiet batch | load avg (1 min) |")
    print("|--:|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|")
    for burners, name, layer, threads, n, r, load in rows:
        print(f"| {burners} | {name} | {layer} | {threads} | {n} | {r['env']:,.0f} | "
              f"{r['call_us']:,.0f} | {r['p90_us']:,.0f} | {r['parallel_share']:.0%} | "
              f"{r['single']:,.0f} | {r['env'] / r['single']:.2f} | "
              f"{r['env'] / quiet[n]:.2f} | {load:.1f} |")


if __name__ == "__main__":
    main()
