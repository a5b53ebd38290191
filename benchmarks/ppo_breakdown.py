"""Where PPO's time goes: end-to-end env-steps/s of a training config, split by phase.

    python benchmarks/ppo_breakdown.py [--configs configs/train/acts_hover_fast.yaml ...]
        [--iterations 6] [--repeats 3] [--save DIR]

Each config's env and PPO are built exactly as ``multilift train`` builds them (its
thread plan, ``make_train_env``, ``algorithm_kwargs``); after a warm-up rollout and
update (compile), ``--iterations`` PPO iterations (one rollout of ``n_steps x n_envs``
transitions and one update each) are timed, split into

- **env**: the batch's ``step`` (physics, observation, reward, resets), with the
  episode statistics of ``VecMonitor``;
- **policy**: the policy's forward pass during the rollout (sampling, values, log-probs);
- **buffer + loop**: the rest of the rollout (the rollout buffer, SB3's per-step Python);
- **update**: ``PPO.train`` (returns and advantages are in the rollout).

Configs are interleaved within each repeat; the table gives medians over ``--repeats``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402
from _tables import Tables  # noqa: E402

DEFAULT_CONFIGS = [ROOT / "configs/train/acts_hover_fast.yaml",
                   ROOT / "configs/train/acts_hover_analytic.yaml"]


def _timed(owner: Any, name: str, clock: dict[str, float]) -> None:
    """Replace ``owner.name`` by a wrapper that adds its wall time to ``clock[name]``."""
    inner = getattr(owner, name)

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            clock[name] += time.perf_counter() - start

    setattr(owner, name, wrapper)


class Setup:
    """One config's env and model, instrumented, kept across repeats."""

    def __init__(self, path: Path) -> None:
        import stable_baselines3 as sb3

        from multilift.training.sb3 import load_train_config, make_train_env
        from multilift.training.threads import apply_thread_plan, plan_threads

        self.name = path.stem
        self.cfg = load_train_config(path)
        self.plan = plan_threads(self.cfg.n_envs)
        apply_thread_plan(self.plan)
        import numba
        import torch

        #: The threads that ran (the plan's, capped by ``NUMBA_NUM_THREADS``): numba, torch.
        self.threads = (numba.get_num_threads(), torch.get_num_threads())
        self.vec = make_train_env(self.cfg)
        kwargs = {"verbose": 0, "device": "cpu", "seed": 0, **self.cfg.algorithm_kwargs}
        self.model = getattr(sb3, self.cfg.algorithm)(self.cfg.policy, self.vec, **kwargs)
        self.rollout = self.model.n_steps * self.cfg.n_envs
        self.clock = {"step_wait": 0.0, "forward": 0.0, "collect_rollouts": 0.0,
                      "train": 0.0}
        _timed(self.vec, "step_wait", self.clock)
        _timed(self.model.policy, "forward", self.clock)
        _timed(self.model, "collect_rollouts", self.clock)
        _timed(self.model, "train", self.clock)
        self.model.learn(self.rollout)  # warm-up: compile, first rollout and update

    def run(self, iterations: int) -> dict[str, float]:
        """Time ``iterations`` PPO iterations; steps/s and the share of each phase."""
        from multilift.training.threads import apply_thread_plan

        apply_thread_plan(self.plan)
        for key in self.clock:
            self.clock[key] = 0.0
        start = time.perf_counter()
        self.model.learn(iterations * self.rollout, reset_num_timesteps=False)
        wall = time.perf_counter() - start
        c = self.clock
        return {"steps_per_s": iterations * self.rollout / wall,
                "env": c["step_wait"] / wall, "policy": c["forward"] / wall,
                "buffer": (c["collect_rollouts"] - c["step_wait"] - c["forward"]) / wall,
                "update": c["train"] / wall}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--configs", nargs="+", type=Path, default=DEFAULT_CONFIGS)
    parser.add_argument("--iterations", type=int, default=6,
                        help="PPO iterations timed per repeat")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--save", metavar="DIR",
                        help="also write the table as DIR/table.json (for the docs)")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    print(describe())
    tables = Tables(sys.argv[1:] if argv is None else argv)
    setups = [Setup(p) for p in args.configs]
    results: dict[str, list[dict[str, float]]] = {s.name: [] for s in setups}
    for _ in range(args.repeats):
        for s in setups:
            results[s.name].append(s.run(args.iterations))
    tables.table(f"Medians of {args.repeats} repeats x {args.iterations} PPO iterations, "
                 "configs interleaved",
                 ["config", "copies", "rollout", "threads (numba, torch)", "env-steps/s", "env",
                  "policy forward", "buffer + loop", "update"])
    for s in setups:
        med = {k: statistics.median(r[k] for r in results[s.name])
               for k in results[s.name][0]}
        tables.row(s.name, str(s.cfg.n_envs), str(s.rollout),
                   f"{s.threads[0]}, {s.threads[1]}",
                   f"{med['steps_per_s']:,.0f}", f"{med['env']:.0%}", f"{med['policy']:.0%}",
                   f"{med['buffer']:.0%}", f"{med['update']:.0%}")
        s.vec.close()
    tables.save(args.save)


if __name__ == "__main__":
    main()
