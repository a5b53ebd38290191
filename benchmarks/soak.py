"""Soak test: millions of batched steps under random and adversarial actions.

For each system (``multilift/ACTS-v1``, ``multilift/FlyCrane-v1``) this steps
``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` (the
compiled batch, NEXT_STEP autoreset) through every combination of

- every shipped scenario of the system (``--scenarios`` to choose),
- both fidelities (``rigid_body``, ``ideal_thrust``),
- the action patterns below,

splitting ``--steps`` copy-steps per system evenly over the combinations. Action patterns
(normalised actions, the env's default action level; the env clips to [-1, 1]):

- ``random``: uniform in [-1, 1];
- ``bang-bang``: each entry -1 or +1 at random, held for a random 1-20 steps;
- ``extremes``: entries of magnitude up to 1e30 (finite, NaN-free) and +-float32 max;
- ``sign-flip``: one random +-1 action whose sign flips every step;
- ``zero``: the trim (hover) action.

It reports per system: copy-steps, exceptions (caught and counted by type: the env is
rebuilt and the run goes on), non-finite observation and reward entries, terminations
by reason (the vector env's ``info["termination"]`` array), and the process's peak
resident memory (``ru_maxrss``) after the first env is built and at the end, with the
current RSS (``/proc/self/statm``) at both points (flat memory: no leak).

Usage::

    nice -n 19 python benchmarks/soak.py [--steps 1000000] [--num-envs 64] [--seed 0]
        [--systems acts flycrane] [--scenarios acts/hover flycrane/nominal ...] [--save DIR]
"""

from __future__ import annotations

import argparse
import collections
import itertools
import os
import resource
import sys
import time
import traceback
from typing import Any

import gymnasium as gym
import numpy as np

import multilift  # noqa: F401  (registers the ids)
from multilift.envs.core.scenario import scenario_names

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402
from _tables import Tables  # noqa: E402

SYSTEMS = {"acts": "multilift/ACTS-v1", "flycrane": "multilift/FlyCrane-v1"}
FIDELITIES = ("rigid_body", "ideal_thrust")
PATTERNS = ("random", "bang-bang", "extremes", "sign-flip", "zero")


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far (MB; ru_maxrss is in KiB on Linux)."""
    scale = 1.0 / 1024.0 if sys.platform != "darwin" else 1.0 / 1024.0**2
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale


def current_rss_mb() -> float:
    """Present resident memory (MB), from /proc/self/statm; nan where it does not exist."""
    try:
        with open("/proc/self/statm", encoding="ascii") as fh:
            pages = int(fh.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 1024.0**2
    except (OSError, ValueError):
        return float("nan")


class Actions:
    """Action batches (N, size) of one pattern, from one generator."""

    def __init__(self, pattern: str, shape: tuple[int, int], rng: np.random.Generator) -> None:
        self.pattern, self.shape, self.rng = pattern, shape, rng
        self._held = rng.choice([-1.0, 1.0], size=shape)
        self._hold_left = rng.integers(1, 21, size=shape)
        self._flip = rng.choice([-1.0, 1.0], size=shape)

    def __call__(self) -> np.ndarray:
        rng, shape = self.rng, self.shape
        if self.pattern == "random":
            return rng.uniform(-1.0, 1.0, shape)
        if self.pattern == "bang-bang":
            self._hold_left -= 1
            renew = self._hold_left <= 0
            self._held[renew] = rng.choice([-1.0, 1.0], size=int(renew.sum()))
            self._hold_left[renew] = rng.integers(1, 21, size=int(renew.sum()))
            return self._held.copy()
        if self.pattern == "extremes":
            mags = 10.0 ** rng.uniform(0.0, 30.0, shape)
            out = rng.choice([-1.0, 1.0], size=shape) * mags
            f32 = float(np.finfo(np.float32).max)
            corner = rng.random(shape) < 0.1
            out[corner] = np.sign(out[corner]) * f32
            return out
        if self.pattern == "sign-flip":
            self._flip = -self._flip
            return self._flip.copy()
        return np.zeros(shape)


def soak_system(system: str, scenarios: list[str], steps: int, num_envs: int, seed: int,
                log: bool = True) -> dict[str, Any]:
    """Soak one system; returns its counts (see the module docstring)."""
    env_id = SYSTEMS[system]
    combos = list(itertools.product(scenarios, FIDELITIES, PATTERNS))
    per_combo = -(-steps // (len(combos) * num_envs))  # vector steps per combination
    exceptions: collections.Counter[str] = collections.Counter()
    reasons: collections.Counter[str] = collections.Counter()
    non_finite_obs = non_finite_reward = copy_steps = 0
    examples: list[str] = []
    rss_start: tuple[float, float] | None = None
    t0 = time.perf_counter()
    for k, (scenario, fidelity, pattern) in enumerate(combos):
        rng = np.random.default_rng([seed, k])
        try:
            env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                               scenario=scenario, fidelity=fidelity)
            obs, _ = env.reset(seed=seed + 1000 * k)
        except Exception as err:  # noqa: BLE001  (counted, reported)
            exceptions[f"make/reset {type(err).__name__}"] += 1
            examples.append(f"{scenario} {fidelity}: {traceback.format_exc(limit=3)}")
            continue
        if rss_start is None:
            rss_start = (peak_rss_mb(), current_rss_mb())
        actions = Actions(pattern, env.action_space.shape, rng)
        non_finite_obs += int(np.size(obs) - np.count_nonzero(np.isfinite(obs)))
        for _ in range(per_combo):
            try:
                obs, reward, terminated, truncated, info = env.step(actions())
            except Exception as err:  # noqa: BLE001  (counted; the env is rebuilt)
                exceptions[f"step {type(err).__name__}"] += 1
                if len(examples) < 5:
                    examples.append(f"{scenario} {fidelity} {pattern}: {err}")
                env.close()
                env = gym.make_vec(env_id, num_envs=num_envs,
                                   vectorization_mode="vector_entry_point",
                                   scenario=scenario, fidelity=fidelity)
                obs, _ = env.reset(seed=int(rng.integers(1 << 30)))
                continue
            copy_steps += num_envs
            non_finite_obs += int(obs.size - np.count_nonzero(np.isfinite(obs)))
            non_finite_reward += int(reward.size - np.count_nonzero(np.isfinite(reward)))
            for reason in info["termination"][terminated | truncated]:
                reasons[str(reason)] += 1
        env.close()
        if log:
            print(f"  {system} {k + 1}/{len(combos)} {scenario} {fidelity} {pattern}: "
                  f"{copy_steps} copy-steps, {time.perf_counter() - t0:.0f} s",
                  file=sys.stderr, flush=True)
    start = rss_start or (float("nan"), float("nan"))
    return {
        "system": system, "copy_steps": copy_steps, "combinations": len(combos),
        "exceptions": dict(exceptions), "non_finite_obs": non_finite_obs,
        "non_finite_reward": non_finite_reward, "terminations": dict(reasons),
        "peak_rss_start_mb": start[0], "peak_rss_end_mb": peak_rss_mb(),
        "rss_start_mb": start[1], "rss_end_mb": current_rss_mb(),
        "wall_s": time.perf_counter() - t0, "examples": examples,
    }


def table(rows: list[dict[str, Any]], tables: Tables) -> None:
    """Print (and keep in ``tables``) the Markdown table of the soak."""
    tables.table("Soak", ["system", "copy-steps", "combinations", "exceptions",
                          "non-finite obs / reward", "terminations by reason",
                          "peak RSS start → end (MB)", "RSS start → end (MB)", "wall (s)"])
    for r in rows:
        exc = ", ".join(f"{k}: {v}" for k, v in r["exceptions"].items()) or "0"
        term = ", ".join(f"{k} {v}" for k, v in sorted(r["terminations"].items())) or "-"
        tables.row(r["system"], f"{r['copy_steps']:,}", str(r["combinations"]), exc,
                   f"{r['non_finite_obs']} / {r['non_finite_reward']}", term,
                   f"{r['peak_rss_start_mb']:.0f} → {r['peak_rss_end_mb']:.0f}",
                   f"{r['rss_start_mb']:.0f} → {r['rss_end_mb']:.0f}", f"{r['wall_s']:.0f}")


def main(argv: list[str] | None = None) -> int:
    """Run the soak and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000,
                        help="copy-steps per system (default 1000000)")
    parser.add_argument("--num-envs", type=int, default=64, help="copies per batch")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--systems", nargs="+", default=list(SYSTEMS), choices=list(SYSTEMS))
    parser.add_argument("--scenarios", nargs="+",
                        help="scenarios (system/name; default: every shipped one)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    parser.add_argument("--save", metavar="DIR",
                        help="also write the table as DIR/table.json (for the docs)")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    print(describe())
    tables = Tables(sys.argv[1:] if argv is None else argv)
    print(f"soak: {args.steps} copy-steps per system, N = {args.num_envs}, seed {args.seed}, "
          f"patterns {', '.join(PATTERNS)}, fidelities {', '.join(FIDELITIES)}")
    rows = []
    for system in args.systems:
        names = [s for s in (args.scenarios or scenario_names(system))
                 if s.partition("/")[0] == system]
        print(f"{system}: scenarios {', '.join(names)}")
        rows.append(soak_system(system, names, args.steps, args.num_envs, args.seed,
                                log=not args.quiet))
    table(rows, tables)
    tables.save(args.save)
    for r in rows:
        for ex in r["examples"]:
            print(f"\n{r['system']} example: {ex}")
    bad = any(r["exceptions"] or r["non_finite_obs"] or r["non_finite_reward"] for r in rows)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
