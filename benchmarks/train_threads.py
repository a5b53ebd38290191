"""PPO steps/s with the shipped training config, by thread setting and background load.

    python benchmarks/train_threads.py [--timesteps 65536] [--repeats 3]
        [--configs configs/train/acts_hover.yaml configs/train/acts_hover_analytic.yaml]

Each measurement is a fresh process (thread pools are fixed at import) that trains
a config's PPO (default ``configs/train/acts_hover.yaml``; same env and algorithm
arguments, fewer steps) and reports env steps per second of ``model.learn``; several
``--configs`` (e.g. the MuJoCo and the analytic backend) are interleaved. Settings
compared:

- ``plan``: the thread plan ``multilift train`` applies (``training/threads.py``) over the
  compiled batch (``BatchedVecEnv``);
- ``default``: numba's and torch's default threads (one per core each) over the batch;
- ``dummy``: the plan's threads over SB3's ``DummyVecEnv`` of single envs.

each with 0 and 1 competing busy processes (a Python spin loop per process). The table
gives medians over ``--repeats``, configurations interleaved within each repeat.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "train" / "acts_hover.yaml"

CHILD = r"""
import json, os, sys, time
setting, timesteps = sys.argv[1], int(sys.argv[2])
import yaml
cfg = yaml.safe_load(open(sys.argv[3]))
from multilift.training.threads import apply_thread_plan, plan_threads
if setting != "default":
    apply_thread_plan(plan_threads(cfg["n_envs"]))
import gymnasium as gym
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv
import multilift
if setting == "dummy":
    vec = DummyVecEnv([lambda: gym.make(cfg["env_id"], **cfg["env_kwargs"])] * cfg["n_envs"])
else:
    from multilift.training.vec_env import BatchedVecEnv
    vec = BatchedVecEnv(cfg["env_id"], cfg["n_envs"], seed=0, **cfg["env_kwargs"])
model = PPO("MlpPolicy", vec, device="cpu", seed=0, **cfg["algorithm_kwargs"])
rollout = cfg["algorithm_kwargs"]["n_steps"] * cfg["n_envs"]
model.learn(rollout)  # warm-up: compile, first rollout and update
start = time.perf_counter()
model.learn(timesteps, reset_num_timesteps=False)
wall = time.perf_counter() - start
import numba
print(json.dumps({"steps_per_s": timesteps / wall, "numba": numba.get_num_threads(),
                  "torch": torch.get_num_threads()}))
"""


def busy(n: int) -> list[subprocess.Popen]:
    """Start ``n`` competing busy processes."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def measure(setting: str, timesteps: int, load: int, config: Path = CONFIG
            ) -> dict[str, float]:
    """Steps/s of one fresh training process under ``load`` busy processes."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("OMP_NUM_THREADS", "NUMBA_NUM_THREADS", "MKL_NUM_THREADS")}
    hogs = busy(load)
    try:
        out = subprocess.run([sys.executable, "-c", CHILD, setting, str(timesteps),
                              str(config)], capture_output=True, text=True, env=env,
                             check=True, timeout=3600)
    finally:
        for h in hogs:
            h.kill()
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--timesteps", type=int, default=65536)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--settings", nargs="+", default=["plan", "default", "dummy"])
    parser.add_argument("--loads", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--configs", type=Path, nargs="+", default=[CONFIG])
    args = parser.parse_args()
    results: dict[tuple[str, str, int], list[dict[str, float]]] = {}
    for _ in range(args.repeats):
        for load in args.loads:
            for config in args.configs:
                for setting in args.settings:
                    results.setdefault((config.name, setting, load), []).append(
                        measure(setting, args.timesteps, load, config))
    print(f"PPO, {args.timesteps} timed steps, {os.cpu_count()} cores, median of "
          f"{args.repeats}, {time.strftime('%Y-%m-%d')}")
    print("| config | setting | competing processes | numba threads | torch threads | "
          "PPO steps/s |")
    print("|---|---|--:|--:|--:|--:|")
    for (name, setting, load), runs in results.items():
        print(f"| {name} | {setting} | {load} | {runs[0]['numba']:.0f} | "
              f"{runs[0]['torch']:.0f} | "
              f"{statistics.median(r['steps_per_s'] for r in runs):,.0f} |")


if __name__ == "__main__":
    main()
