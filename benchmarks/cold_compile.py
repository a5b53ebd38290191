"""CPU and wall time of the first env step after an install, on a cold numba cache.

For each id (``--ids``, default the ACTS), two fresh processes share one empty
``NUMBA_CACHE_DIR``: the first (cold) makes the env, resets and steps it once, compiling
the kernels and writing the cache; the second (warm) does the same and loads them. The
table gives each process's CPU time (user + system) and wall time; with ``--top K`` the
cold process's K costliest compilations follow (numba's ``numba:compile`` events: the CPU
time of each compiled function's own typing, lowering and optimisation, without that of
the functions it compiled in turn, so they add up to the compile).

Run: ``python benchmarks/cold_compile.py [--ids multilift/ACTS-v1 multilift/FPR-v1]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

#: What one fresh process runs: the first step of ``argv[1]``, then its times as JSON.
_PROBE = r"""
import json, resource, sys, time
from collections import Counter
from numba.core import event

class Timer(event.Listener):
    # CPU seconds of each numba:compile event, its own (the nested compilations left out).
    def __init__(self):
        self.stack, self.own = [], Counter()
    def on_start(self, ev):
        self.stack.append([time.process_time(), 0.0])
    def on_end(self, ev):
        t0, nested = self.stack.pop()
        spent = time.process_time() - t0
        d = ev.data.get("dispatcher") if ev.data else None
        name = f"{d.py_func.__module__}.{d.py_func.__qualname__}" if d is not None else "?"
        self.own[name] += spent - nested
        if self.stack:
            self.stack[-1][1] += spent

timer = Timer()
top = int(sys.argv[2])
if top:
    event.register("numba:compile", timer)
t0 = time.perf_counter()
import gymnasium as gym
import numpy as np
import multilift  # noqa: F401 - registers the ids
env = gym.make(sys.argv[1])
env.reset(seed=0)
env.step(np.zeros(env.action_space.shape, env.action_space.dtype))
wall = time.perf_counter() - t0
usage = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"cpu_s": usage.ru_utime + usage.ru_stime, "wall_s": wall,
                  "top": timer.own.most_common(top)}))
"""


def first_step(env_id: str, cache_dir: str, top: int) -> dict:
    """One fresh process's first step of ``env_id`` with ``cache_dir`` as numba's cache."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    out = subprocess.run([sys.executable, "-c", _PROBE, env_id, str(top)], env=env,
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> None:
    """Print the cold and warm first-step times of each id (and the costliest compiles)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--ids", nargs="+", default=["multilift/ACTS-v1"],
                        help="Gymnasium ids, each measured on its own empty cache")
    parser.add_argument("--top", type=int, default=8,
                        help="list the cold process's costliest compilations (0: none)")
    args = parser.parse_args(argv)
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from _machine import describe

    print(describe())
    print(f"{'id':28s} {'cold CPU s':>10s} {'cold wall s':>11s} {'warm CPU s':>10s} "
          f"{'warm wall s':>11s}")
    tops = []
    for env_id in args.ids:
        with tempfile.TemporaryDirectory(prefix="multilift-cold-") as cache:
            cold = first_step(env_id, cache, args.top)
            warm = first_step(env_id, cache, 0)
        print(f"{env_id:28s} {cold['cpu_s']:10.1f} {cold['wall_s']:11.1f} "
              f"{warm['cpu_s']:10.1f} {warm['wall_s']:11.1f}", flush=True)
        tops.append((env_id, cold["top"]))
    for env_id, top in tops:
        if top:
            print(f"\n{env_id}: costliest compilations (CPU s, own)")
            for name, seconds in top:
                print(f"  {seconds:8.1f}  {name}")


if __name__ == "__main__":
    main()
