"""Env-steps/s of the batched multi-agent env beside the single-agent batch, side by side.

Both step N copies of the same system at the same action level with the same zero
(trim) action, in the compiled multi-threaded batch: ``multilift.envs.parallel_vec_env``
(actions ``[N, n_agents, act_dim]``, local observations ``[N, n_agents, obs_dim]``,
rewards ``[N, n_agents]``) and ``gymnasium.make_vec(..., vectorization_mode=
"vector_entry_point")``. They are interleaved: each repeat times ``--steps`` steps of
one, then of the other, on the same machine at the same moment; the table gives the
medians over ``--repeats`` of env-steps/s (N x calls/s) and of the per-repeat ratio.
The multi-agent env runs with ``--communication`` (neighbours' states, delay 2, drop
rate 0.1: the slowest option, which draws the losses from every copy's generator) or
without it.

Usage::

    python benchmarks/multiagent.py [--systems ACTS FlyCrane] [--num-envs 64]
        [--steps 300] [--repeats 7] [--communication]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import gymnasium as gym
import numpy as np

import multilift
from multilift.envs import parallel_vec_env
from multilift.envs.core.system_spec import spec_of_multiagent_name

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402

#: The multi-agent systems measured by default.
DEFAULT_SYSTEMS = ("ACTS", "FlyCrane")
LONG_HOVER = {"base": "hover", "task": {"kind": "hover", "duration_s": 1.0e6}}


def _rate(step, action, steps: int, num: int) -> float:
    start = time.perf_counter()
    for _ in range(steps):
        step(action)
    return num * steps / (time.perf_counter() - start)


def bench(system: str, num: int, steps: int, repeats: int, communication: bool) -> dict:
    spec = spec_of_multiagent_name(system)
    prefix = spec.key
    kwargs = {"scenario": {**LONG_HOVER, "name": f"{prefix}/long-hover"}}
    single = gym.make_vec(spec.gym_id, num_envs=num, vectorization_mode="vector_entry_point",
                          **kwargs)
    comm = {"neighbours": True, "delay_steps": 2, "drop_rate": 0.1} if communication else None
    multi = parallel_vec_env(system, num, communication=comm, **kwargs)
    single.reset(seed=0)
    multi.reset(seed=0)
    a_single = np.zeros(single.action_space.shape)
    a_multi = np.zeros((num, multi.n_agents, multi.act_dim))
    for _ in range(20):  # warm-up
        single.step(a_single)
        multi.step(a_multi)
    rates_s, rates_m, ratios = [], [], []
    for _ in range(repeats):
        s = _rate(single.step, a_single, steps, num)
        m = _rate(multi.step, a_multi, steps, num)
        rates_s.append(s)
        rates_m.append(m)
        ratios.append(m / s)
    single.close()
    multi.close()
    return {"system": system, "single": statistics.median(rates_s),
            "multi": statistics.median(rates_m), "ratio": statistics.median(ratios)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--systems", nargs="+", default=list(DEFAULT_SYSTEMS))
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--communication", action="store_true")
    args = parser.parse_args()
    print(f"multilift {multilift.__version__}; {describe()}")
    print(f"N = {args.num_envs}, {args.steps} steps x {args.repeats} repeats, "
          f"communication={'on' if args.communication else 'off'}")
    print("| system | single-agent batch (env-steps/s) | multi-agent batch (env-steps/s) | "
          "ratio |")
    print("|---|---|---|---|")
    for system in args.systems:
        r = bench(system, args.num_envs, args.steps, args.repeats, args.communication)
        print(f"| {r['system']} | {r['single']:.0f} | {r['multi']:.0f} | {r['ratio']:.3f} |")


if __name__ == "__main__":
    main()
