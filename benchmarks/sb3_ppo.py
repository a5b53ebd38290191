"""End-to-end stable-baselines3 PPO training steps/s on ACTS-v1 hover.

For each fidelity (``rigid_body``, ``ideal_thrust``) and number of copies ``n_envs``
(1, 2, 8), builds ``gym.make("multilift/ACTS-v1", scenario="acts/hover",
action_level="thrust_vector", fidelity=...)`` copies in SB3's ``DummyVecEnv`` and, for
n_envs > 1, ``SubprocVecEnv`` (fork; ``--vec dummy`` skips it) and multilift's
``BatchedVecEnv`` (the compiled batch, ``--vec batched``), a CPU
``PPO("MlpPolicy")`` with a rollout of ``--rollout`` transitions in all
(``n_steps = rollout // n_envs``), ``batch_size`` ``--batch-size`` and SB3's other
defaults (10 epochs, 64-64 MLP), then

1. warms up with one rollout + update (``learn(rollout)``),
2. times ``learn(--timesteps)``, split by a callback into rollout collection (env steps
   + policy inference) and the PPO updates,
3. times the same vec env alone, ``--timesteps / n_envs`` ``vec.step`` calls with a
   fixed hover action (no policy), for the env's share.

Configurations are interleaved within each repeat (each repeat visits every one), and
the table gives medians over ``--repeats``. torch uses ``--torch-threads`` threads.

Usage::

    python benchmarks/sb3_ppo.py [--timesteps 4096] [--repeats 2] [--n-envs 1 2 8]
        [--fidelities rigid_body ideal_thrust] [--vec dummy subproc] [--save DIR]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

import multilift  # noqa: F401  (registers the ids)
from multilift.training.vec_env import BatchedVecEnv

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402
from _tables import Tables  # noqa: E402
from env_step import hover_action  # noqa: E402

ENV_ID = "multilift/ACTS-v1"


def env_factory(fidelity: str) -> Any:
    def make() -> gym.Env:

        return gym.make(ENV_ID, scenario="acts/hover", action_level="thrust_vector",
                        fidelity=fidelity)

    return make


class RolloutTimer(BaseCallback):
    """Accumulates wall time spent collecting rollouts (the rest of learn is updates)."""

    def __init__(self) -> None:
        super().__init__()
        self.collect_s = 0.0
        self._t0 = 0.0

    def _on_rollout_start(self) -> None:
        self._t0 = time.perf_counter()

    def _on_rollout_end(self) -> None:
        self.collect_s += time.perf_counter() - self._t0

    def _on_step(self) -> bool:
        return True


class Setup:
    """One configuration: its vec env, PPO model and hover action, kept across repeats."""

    def __init__(self, fidelity: str, n_envs: int, vec: str, rollout: int, batch_size: int
                 ) -> None:
        self.fidelity, self.n_envs, self.vec = fidelity, n_envs, vec
        if vec == "batched":
            self.venv = BatchedVecEnv(ENV_ID, n_envs, seed=0, scenario="acts/hover",
                                      action_level="thrust_vector", fidelity=fidelity)
        else:
            cls = SubprocVecEnv if vec == "subproc" else DummyVecEnv
            kwargs = {"start_method": "fork"} if vec == "subproc" else None
            self.venv = make_vec_env(env_factory(fidelity), n_envs=n_envs, seed=0,
                                     vec_env_cls=cls, vec_env_kwargs=kwargs)
        n_steps = max(rollout // n_envs, 1)
        self.model = PPO("MlpPolicy", self.venv, n_steps=n_steps,
                         batch_size=min(batch_size, n_steps * n_envs), seed=0, device="cpu",
                         verbose=0)
        probe = env_factory(fidelity)()
        probe.reset(seed=0)
        self.action = np.tile(hover_action(probe), (n_envs, 1))
        probe.close()
        self.model.learn(total_timesteps=n_steps * n_envs)  # warm-up: JIT, first update

    def run(self, timesteps: int) -> dict[str, float]:
        timer = RolloutTimer()
        before = self.model.num_timesteps
        t0 = time.perf_counter()
        self.model.learn(total_timesteps=timesteps, callback=timer, reset_num_timesteps=False)
        wall = time.perf_counter() - t0
        done = self.model.num_timesteps - before  # learn runs whole rollouts
        self.venv.reset()
        calls = max(timesteps // self.n_envs, 1)
        t1 = time.perf_counter()
        for _ in range(calls):
            self.venv.step(self.action)
        env_wall = time.perf_counter() - t1
        return {
            "train": done / wall,
            "collect": done / timer.collect_s,
            "update_share": (wall - timer.collect_s) / wall,
            "env_only": calls * self.n_envs / env_wall,
        }

    def close(self) -> None:
        self.venv.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--timesteps", type=int, default=4096, help="timed timesteps per run")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--n-envs", type=int, nargs="+", default=[1, 2, 8])
    parser.add_argument("--fidelities", nargs="+", choices=["rigid_body", "ideal_thrust"],
                        default=["rigid_body", "ideal_thrust"])
    parser.add_argument("--vec", nargs="+", choices=["dummy", "subproc", "batched"],
                        default=["dummy", "subproc", "batched"])
    parser.add_argument("--rollout", type=int, default=1024,
                        help="transitions per PPO rollout, all copies together")
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--torch-threads", type=int, default=1)
    parser.add_argument("--save", metavar="DIR",
                        help="also write the table as DIR/table.json (for the docs)")
    args = parser.parse_args()
    print(describe())
    tables = Tables(sys.argv[1:])
    torch.set_num_threads(args.torch_threads)
    title = (f"PPO MlpPolicy (CPU, torch {torch.__version__}, {args.torch_threads} "
             f"thread(s)), rollout {args.rollout} transitions, batch {args.batch_size}, "
             f"10 epochs; {ENV_ID} acts/hover, thrust_vector, 100 Hz; medians of "
             f"{args.repeats} x {args.timesteps} timesteps, configurations interleaved")
    setups = [Setup(f, n, v, args.rollout, args.batch_size)
              for f in args.fidelities for v in args.vec for n in args.n_envs
              if not (v == "subproc" and n == 1)]
    results: dict[int, list[dict[str, float]]] = {id(s): [] for s in setups}
    for _ in range(args.repeats):
        for s in setups:
            results[id(s)].append(s.run(args.timesteps))
    tables.table(title, ["fidelity", "vec env", "n_envs", "PPO train steps/s",
                         "rollout-collection steps/s", "update share of wall",
                         "env-only steps/s (no policy)", "drone-steps/s (train)"])
    for s in setups:
        med = {k: statistics.median(r[k] for r in results[id(s)]) for k in results[id(s)][0]}
        tables.row(s.fidelity, s.vec, str(s.n_envs), f"{med['train']:.0f}",
                   f"{med['collect']:.0f}", f"{med['update_share']:.0%}",
                   f"{med['env_only']:.0f}", f"{3 * med['train']:.0f}")
        s.close()
    tables.save(args.save)


if __name__ == "__main__":
    main()
