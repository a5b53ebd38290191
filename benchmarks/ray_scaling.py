"""Scale-out on Ray: the same bench sweep here and on Ray, and RLlib PPO against SB3 PPO.

    python benchmarks/ray_scaling.py [--seeds 4] [--repeats 2] [--steps 12288]

Needs the ``[distributed]`` extra (and ``[dev]`` for stable-baselines3).

1. **Bench sweep** (``run_benchmark``: acts/hover, acts/trig-50hz and acts/comm-loss with
   their suite baselines, ``--seeds`` seeds): flown one by one here, and as Ray tasks on
   a local Ray of 2 CPUs (2 workers), interleaved repeat by repeat; the Ray instance is
   started once (its start-up time is printed apart) and its workers are warmed by one
   run first. The two results are checked to be identical.
2. **Training throughput** on the ACTS multi-agent env (hover, velocity level,
   rigid-body quadrotors, one policy shared by the three agents): team env steps/s of
   ``PPO.learn`` (stable-baselines3 over the compiled batch, 16 copies,
   ``multilift train --multi-agent``'s adapter) and of ``Algorithm.train`` (RLlib,
   ``multilift train --backend rllib``'s algorithm: 1 env runner with 16 envs, the
   learner in this process), with the same rollout (4,096 team steps = 12,288 agent
   transitions), minibatch (2,048 transitions), 10 epochs and network (128, 128).
   Build and the first iteration (compilation, actor start-up) are excluded.

Medians over ``--repeats``; the machine is shared, so compare ratios.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path
from tempfile import TemporaryDirectory

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402

SCENARIOS = ["acts/hover", "acts/trig-50hz", "acts/comm-loss"]
ENV_KWARGS = {"scenario": "acts/hover", "action_level": "velocity", "fidelity": "rigid_body"}
ROLLOUT_TEAM_STEPS, MINIBATCH, EPOCHS, NET = 4096, 2048, 10, [128, 128]


def bench_sweep(seeds: int, repeats: int) -> None:
    from multilift.evaluation.ray_session import ray_session
    from multilift.evaluation.runner import run_benchmark

    kwargs = {"scenarios": SCENARIOS, "seeds": seeds, "progress": False}
    start = time.perf_counter()
    times: dict[str, list[float]] = {"here": [], "ray": []}
    with ray_session("local", num_cpus=2), TemporaryDirectory() as tmp:
        startup = time.perf_counter() - start
        # Warm: numba's on-disk cache here, and both Ray workers' imports.
        run_benchmark(out_dir=Path(tmp) / "warm", scenarios=["acts/hover"], seeds=2,
                      ray_address="local", progress=False)
        docs = {}
        for r in range(repeats):
            for where in ("here", "ray"):
                t = time.perf_counter()
                docs[where] = run_benchmark(out_dir=Path(tmp) / f"{where}{r}",
                                            ray_address="local" if where == "ray" else None,
                                            **kwargs)
                times[where].append(time.perf_counter() - t)
    same = docs["here"]["runs"] == docs["ray"]["runs"]
    n = len(docs["here"]["runs"])
    print(f"\n### Bench sweep: {n} runs ({', '.join(SCENARIOS)} x suite baselines x "
          f"{seeds} seeds), median of {repeats}\n")
    print("| where | wall (s) | speed-up |")
    print("|---|--:|--:|")
    here = statistics.median(times["here"])
    for where, label in (("here", "here, one by one"), ("ray", "Ray tasks, 2 workers")):
        wall = statistics.median(times[where])
        print(f"| {label} | {wall:.1f} | {here / wall:.2f}x |")
    print(f"\nRay start-up (local, 2 CPUs): {startup:.1f} s, not included. "
          f"Identical runs: {same}.")


def sb3_rate(steps: int) -> float:
    import torch
    from stable_baselines3 import PPO

    from multilift.training.sb3 import TrainConfig, make_train_env

    torch.set_num_threads(1)
    cfg = TrainConfig(env_kwargs=ENV_KWARGS, multi_agent={"system": "ACTS"}, n_envs=16,
                      total_timesteps=steps, out_dir="unused")
    vec = make_train_env(cfg)
    n_steps = ROLLOUT_TEAM_STEPS // 16
    model = PPO("MlpPolicy", vec, n_steps=n_steps, batch_size=MINIBATCH, n_epochs=EPOCHS,
                policy_kwargs={"net_arch": NET}, device="cpu", seed=0, verbose=0)
    model.learn(n_steps * vec.num_envs)  # first rollout and update: compilation, warm-up
    before, t = model.num_timesteps, time.perf_counter()
    model.learn(steps * 3, reset_num_timesteps=False)  # SB3 counts agent rows
    wall = time.perf_counter() - t
    vec.close()
    return (model.num_timesteps - before) / 3 / wall


def rllib_rate(steps: int) -> float:
    import torch

    from multilift.training.rllib import RLlibTrainConfig, agent_policies, build_algorithm

    torch.set_num_threads(1)
    cfg = RLlibTrainConfig(
        env_kwargs=ENV_KWARGS, multi_agent={"system": "ACTS"}, num_env_runners=1,
        num_envs_per_env_runner=16, total_timesteps=steps, out_dir="unused",
        model={"fcnet_hiddens": NET},
        algorithm_kwargs={"train_batch_size_per_learner": ROLLOUT_TEAM_STEPS,
                          "minibatch_size": MINIBATCH, "num_epochs": EPOCHS})
    algo = build_algorithm(cfg, agent_policies(cfg))
    algo.train()  # warm-up
    done, t = 0, time.perf_counter()
    while done < steps:
        done += int(algo.train()["env_runners"]["num_env_steps_sampled"])
    wall = time.perf_counter() - t
    algo.stop()
    return done / wall


def training(steps: int, repeats: int) -> None:
    from multilift.evaluation.ray_session import ray_session

    rates: dict[str, list[float]] = {"sb3": [], "rllib": []}
    with ray_session("local", num_cpus=2):
        for _ in range(repeats):
            rates["sb3"].append(sb3_rate(steps))
            rates["rllib"].append(rllib_rate(steps))
    print(f"\n### PPO training on the ACTS multi-agent env, shared policy, "
          f"{steps:,} team steps per measurement, median of {repeats}\n")
    print("| path | team env steps/s | agent transitions/s | vs SB3 |")
    print("|---|--:|--:|--:|")
    sb3 = statistics.median(rates["sb3"])
    for key, label in (("sb3", "stable-baselines3, compiled batch of 16"),
                       ("rllib", "RLlib, 1 env runner x 16 envs (Ray, 2 CPUs)")):
        rate = statistics.median(rates[key])
        print(f"| {label} | {rate:,.0f} | {3 * rate:,.0f} | {rate / sb3:.2f}x |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4, help="seeds of the bench sweep")
    parser.add_argument("--repeats", type=int, default=2, help="repeats (medians)")
    parser.add_argument("--steps", type=int, default=12288,
                        help="team env steps per training measurement")
    parser.add_argument("--only", choices=["sweep", "training"], help="one part only")
    args = parser.parse_args()
    print(describe())
    if args.only in (None, "sweep"):
        bench_sweep(args.seeds, args.repeats)
    if args.only in (None, "training"):
        training(args.steps, args.repeats)


if __name__ == "__main__":
    main()
