"""Sim-to-sim agreement: the analytic backend beside MuJoCo, same start, same actions.

Each row flies one system from the same seed on two backends for ``--seconds`` (default
1 s) under the same normalised actions and prints the largest gap of the load and of any
body (mm), of the cable tensions (N), and the share of control periods in which each
backend reported a saturated command (``info["saturated"]``). Pairs: ``analytic`` beside
``ideal_thrust`` (point masses, the thrust vector at once) and ``analytic`` with
``attitude_lag=True`` (rigid-body rotation, the mixer and the rotor limits) beside
``rigid_body``. Actions: ``smooth`` (0.05 sin(2 pi 0.7 t + k), the tests' case),
``random`` (uniform in +-``--amplitude``, drawn per period: at 0.1 it saturates the
rotors, at 0.5 cables go slack and taut again), ``cut`` (quadrotor 0's vertical action at
-1 for 0.05 s, then 0: its cable goes slack and catches it again) and ``drop`` (every
vertical action at -1 for 0.1 s, the team falling with slack cables, then +0.5 for
0.1 s: the cables catch the load). A row stops where either backend's episode ends.
Runs in a few minutes after compilation.
"""

from __future__ import annotations

import argparse
import os
import sys

import gymnasium as gym
import numpy as np

import multilift  # noqa: F401  (registers the ids)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402
from _tables import Tables  # noqa: E402

SYSTEMS = {"acts": ("multilift/ACTS-v1", "thrust_vector"),
           "flycrane": ("multilift/FlyCrane-v1", "velocity")}
PAIRS = (("ideal_thrust", False), ("rigid_body", True))
STILL = {"base": "hover", "task": {"kind": "hover", "duration_s": 30.0}}
KINDS = ("smooth", "random", "cut", "drop")
#: A cable reading below this (N) counts as slack in the table.
_SLACK_N = 1e-3


def _actions(kind: str, size: int, steps: int, amplitude: float, seed: int,
             dt: float) -> np.ndarray:
    t = dt * np.arange(steps)[:, None]
    if kind == "smooth":
        return 0.05 * np.sin(2 * np.pi * 0.7 * t + np.arange(size))
    if kind == "random":
        return np.random.default_rng(seed).uniform(-amplitude, amplitude, (steps, size))
    actions = np.zeros((steps, size))  # the vertical action of each quadrotor: 3 i + 2
    if kind == "cut":
        actions[t[:, 0] < 0.05, 2] = -1.0
    else:  # drop
        actions[t[:, 0] < 0.1, 2::3] = -1.0
        actions[(t[:, 0] >= 0.1) & (t[:, 0] < 0.2), 2::3] = 0.5
    return actions


def compare(system: str, mujoco: str, lag: bool, kind: str, amplitude: float,
            seconds: float, seed: int) -> dict[str, float]:
    """Fly both backends under the same actions; the largest gaps and saturation shares."""
    env_id, level = SYSTEMS[system]
    envs = {"analytic": gym.make(env_id, fidelity="analytic", action_level=level,
                                 scenario=STILL, attitude_lag=lag),
            mujoco: gym.make(env_id, fidelity=mujoco, action_level=level, scenario=STILL)}
    for env in envs.values():
        env.reset(seed=seed)
    dt = envs["analytic"].unwrapped.dt
    steps = int(round(seconds / dt))
    actions = _actions(kind, envs["analytic"].action_space.shape[0], steps, amplitude, seed,
                       dt)
    out = {"load": 0.0, "body": 0.0, "tension": 0.0, "steps": 0.0,
           "sat_analytic": 0.0, "sat_mujoco": 0.0, "slack_analytic": 0.0, "slack_mujoco": 0.0}
    for k in range(steps):
        res = {f: env.step(actions[k].astype(np.float32)) for f, env in envs.items()}
        if any(r[2] or r[3] for r in res.values()):
            break
        a, b = (envs[f].unwrapped.physical_state() for f in ("analytic", mujoco))
        out["load"] = max(out["load"], float(np.abs(a["load_pos"] - b["load_pos"]).max()))
        out["body"] = max(out["body"], out["load"],
                          float(np.abs(a["quad_pos"] - b["quad_pos"]).max()))
        out["tension"] = max(out["tension"],
                             float(np.abs(a["cable_tension"] - b["cable_tension"]).max()))
        out["sat_analytic"] += float(res["analytic"][4]["saturated"])
        out["sat_mujoco"] += float(res[mujoco][4]["saturated"])
        out["slack_analytic"] += float(np.any(a["cable_tension"] < _SLACK_N))
        out["slack_mujoco"] += float(np.any(b["cable_tension"] < _SLACK_N))
        out["steps"] = k + 1.0
    for key in ("sat_analytic", "sat_mujoco", "slack_analytic", "slack_mujoco"):
        out[key] /= max(out["steps"], 1.0)
    return out


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--systems", nargs="+", default=list(SYSTEMS), choices=list(SYSTEMS))
    parser.add_argument("--actions", nargs="+", default=list(KINDS), choices=KINDS)
    parser.add_argument("--amplitude", type=float, default=0.1,
                        help="bound of the random actions (normalised, default 0.1)")
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("--seeds", type=int, nargs="+", default=[3, 4, 5])
    parser.add_argument("--save", metavar="DIR",
                        help="also write the table as DIR/table.json (for the docs)")
    args = parser.parse_args(argv)
    print(f"# analytic beside MuJoCo, {args.seconds:g} s, seeds {args.seeds}; {describe()}")
    tables = Tables(argv)
    tables.table(f"Agreement over {args.seconds:g} s, worst of seeds "
                 + ", ".join(str(s) for s in args.seeds),
                 ["system", "actions", "MuJoCo", "analytic", "load gap, worst seed (mm)",
                  "any body (mm)", "tension (N)", "saturated periods, MuJoCo / analytic",
                  "periods with a slack cable, MuJoCo / analytic", "periods flown"])
    for system in args.systems:
        for kind in args.actions:
            for mujoco, lag in PAIRS:
                rows = [compare(system, mujoco, lag, kind, args.amplitude, args.seconds, s)
                        for s in args.seeds]
                label = {"random": f"random ±{args.amplitude:g}",
                         "smooth": "smooth ±0.05"}.get(kind, kind)
                tables.row(system, label, mujoco, "attitude_lag" if lag else "point mass",
                           f"{max(r['load'] for r in rows) * 1e3:.3f}",
                           f"{max(r['body'] for r in rows) * 1e3:.3f}",
                           f"{max(r['tension'] for r in rows):.3f}",
                           f"{np.mean([r['sat_mujoco'] for r in rows]):.0%} / "
                           f"{np.mean([r['sat_analytic'] for r in rows]):.0%}",
                           f"{np.mean([r['slack_mujoco'] for r in rows]):.0%} / "
                           f"{np.mean([r['slack_analytic'] for r in rows]):.0%}",
                           f"{min(r['steps'] for r in rows):.0f}")
    tables.save(args.save)

if __name__ == "__main__":
    main(sys.argv[1:])
