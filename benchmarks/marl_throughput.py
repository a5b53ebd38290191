"""Env-steps/s of the MARL libraries' paths to the multi-agent envs, side by side.

For one system (default ACTS, long hover, zero actions), each repeat times ``--steps``
team-steps of every path in turn (interleaved), and the table gives the medians over
``--repeats`` of env-steps/s (teams x steps / s) and of the per-repeat ratio to
``parallel_vec_env`` at the same N:

* ``parallel_vec_env``: the compiled batch (arrays ``[N, n_agents, ...]``);
* ``TeamBatchEnv.rollout``: TorchRL rollouts through ``multilift.marl.TeamBatchEnv`` (the
  same batch as one ``EnvBase``; the tensordicts of every step stacked, each rollout going
  on from the last, as a collector's);
* ``SerialEnv(PettingZooWrapper)``: TorchRL's own path, one ``PettingZooWrapper`` of
  ``parallel_env`` per team in a ``SerialEnv``;
* ``SuperSuit``: ``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1`` (one vector slot
  per agent, stepped team by team).

The batch runs at ``--num-envs`` (default 64) and at ``--small-n`` (default 8), where the
slow paths run. Needs the ``[marl]`` extra.

Usage::

    python benchmarks/marl_throughput.py [--system ACTS] [--num-envs 64] [--small-n 8]
        [--steps 100] [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np

import multilift
from multilift.envs import parallel_env, parallel_vec_env

try:  # the [marl] extra; without it the script still answers --help
    import supersuit as ss
    import torch
    from tensordict import TensorDictBase
    from torchrl.envs import EnvBase, SerialEnv
    from torchrl.envs.utils import step_mdp

    from multilift.marl.torchrl_env import GROUP, TeamBatchEnv, pettingzoo_env
    MISSING: ImportError | None = None
except ImportError as err:
    MISSING = err

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402

PREFIX = {"ACTS": "acts", "FlyCrane": "flycrane", "FPR": "fpr"}


def _kwargs(system: str) -> dict:
    """A hover long enough that no path resets during the timing."""
    return {"scenario": {"base": "hover", "name": f"{PREFIX[system]}/long-hover",
                         "task": {"kind": "hover", "duration_s": 1.0e6}}}


def _rollouts(env: EnvBase) -> Callable[[int], None]:
    """run(steps): a rollout of ``steps`` that goes on from the last one (as a collector
    does: the episodes are not reset at each call)."""
    zeros = torch.zeros(env.full_action_spec[GROUP, "action"].shape)
    state = {"td": env.reset()}

    def policy(td: TensorDictBase) -> TensorDictBase:
        return td.set((GROUP, "action"), zeros)

    def run(steps: int) -> None:
        out = env.rollout(steps, policy, auto_reset=False, tensordict=state["td"],
                          break_when_any_done=False)
        state["td"] = step_mdp(out[..., -1])

    return run


def runners(system: str, num: int, slow: bool) -> dict[str, Callable[[int], None]]:
    """Name -> run(steps) for every path at N = ``num`` (the slow ones if ``slow``)."""
    kw = _kwargs(system)
    venv = parallel_vec_env(system, num, **kw)
    venv.reset(seed=0)
    action = np.zeros((num, venv.n_agents, venv.act_dim), dtype=np.float32)

    def run_vec(steps: int) -> None:
        for _ in range(steps):
            venv.step(action)

    out = {"parallel_vec_env": run_vec}
    trl = TeamBatchEnv(system, num, seed=0, **kw)
    out["TeamBatchEnv.rollout"] = _rollouts(trl)
    if slow:
        serial = SerialEnv(num, lambda: pettingzoo_env(system, **kw))
        serial.set_seed(0)
        out["SerialEnv(PettingZooWrapper)"] = _rollouts(serial)
        sv = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(parallel_env(system, **kw)),
                                   num, num_cpus=0, base_class="gymnasium")
        sv.reset(seed=0)
        slot_action = np.zeros((sv.num_envs,) + sv.action_space.shape, dtype=np.float32)

        def run_ss(steps: int) -> None:
            for _ in range(steps):
                sv.step(slot_action)

        out["SuperSuit concat_vec_envs"] = run_ss
    return out


def bench(system: str, num: int, steps: int, repeats: int, slow: bool) -> list[tuple]:
    """Rows (path, N, median env-steps/s, median ratio to parallel_vec_env)."""
    paths = runners(system, num, slow)
    for run in paths.values():  # warm-up
        run(10)
    rates: dict[str, list[float]] = {name: [] for name in paths}
    ratios: dict[str, list[float]] = {name: [] for name in paths}
    for repeat in range(repeats):
        now = {}
        order = list(paths.items())
        for name, run in order if repeat % 2 == 0 else order[::-1]:  # neither always first
            start = time.perf_counter()
            run(steps)
            now[name] = num * steps / (time.perf_counter() - start)
            rates[name].append(now[name])
        for name in paths:
            ratios[name].append(now[name] / now["parallel_vec_env"])
    return [(name, num, statistics.median(rates[name]), statistics.median(ratios[name]))
            for name in paths]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--system", default="ACTS", choices=sorted(PREFIX))
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--small-n", type=int, default=8)
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    if MISSING is not None:
        sys.exit(f"marl_throughput.py needs the [marl] extra (./run test-marl sets up "
                 f".venv-marl): {MISSING}")
    print(f"multilift {multilift.__version__}; {describe()}")
    print(f"{args.system}, zero actions, {args.steps} steps x {args.repeats} repeats "
          "(interleaved); medians")
    print("| path | N | env-steps/s | ratio to parallel_vec_env |")
    print("|---|---|---|---|")
    rows = bench(args.system, args.num_envs, args.steps, args.repeats, slow=False)
    rows += bench(args.system, args.small_n, args.steps, args.repeats, slow=True)
    for name, num, rate, ratio in rows:
        print(f"| {name} | {num} | {rate:.0f} | {ratio:.3f} |")


if __name__ == "__main__":
    main()
