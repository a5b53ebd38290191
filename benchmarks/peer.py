"""Env steps/s and drone-steps/s of a peer quadrotor simulator from PyPI, beside multilift.

Run it with the *peer's* venv python (never install peers into multilift's venv). Peers:

- ``rotorpy`` (3.0, ``pip install torch==2.13.0 "rotorpy[batched]" stable_baselines3``):
  its Gymnasium/SB3 env ``rotorpy.learning.quadrotor_environments.QuadrotorEnv``
  (registered as ``Quadrotor-v0``), a batch of ``num_envs`` single Crazyflies in torch on
  the CPU, RK4 at ``sim_rate`` 100 Hz (one integration step per env step), aerodynamics
  on (its default), ``cmd_vel`` control (its default) with a zero velocity (hover).
- ``crazyflow`` (0.4, ``pip install crazyflow``, JAX on the CPU): ``DroneReachPos-v0``
  through ``gymnasium.make_vec`` (its ``vector_entry_point``), ``so_rpy`` dynamics,
  500 Hz, one physics step per env step, attitude control at hover thrust m g.

For each batch size N (``--sizes``) it times ``--steps`` env steps after a warm-up and
prints env (copy) steps/s = N x calls/s and drone-steps/s. With ``--multilift-python``
(multilift's venv python) it starts ``benchmarks/_multilift_probe.py`` there and
alternates, repeat by repeat, between the peer and multilift (ACTS-v1 single env
through ``gym.make`` and ``vector_entry_point`` batches, rigid_body, ideal_thrust and the
analytic taut-cable backend, hover), never both at once, so both see the same machine
load; medians over ``--repeats``. MuJoCo fidelities are timed up to ``--mujoco-max-n``
copies (a copy is an MjModel and an MjData with a 1 MiB arena), the analytic one at every
size. The last column, simulated drone-seconds per wall second, counts each quadrotor:
what "ahead of the peer per drone" compares. Note what one step is: a multilift step is a
100 Hz control period of 6 physics substeps (600 Hz) for a team of 3 quadrotors, cables
and load; a rotorpy step is one 100 Hz RK4 step of one quadrotor; a crazyflow step one
500 Hz step of one.

Usage (see benchmarks/README.md for making the venvs)::

    /tmp/peer-rotorpy/bin/python benchmarks/peer.py --peer rotorpy \\
        --multilift-python .venv/bin/python
    /tmp/peer-crazyflow/bin/python benchmarks/peer.py --peer crazyflow \\
        --multilift-python .venv/bin/python --sizes 64 1024 8192 16384
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402


class RotorpyPeer:
    """rotorpy's batched QuadrotorEnv (SB3 VecEnv API), hover by zero velocity command."""

    name = "rotorpy"
    physics = "100 Hz RK4, 1 step/env step, aero on"

    def __init__(self, n: int) -> None:
        import rotorpy
        from rotorpy.learning.quadrotor_environments import QuadrotorEnv
        from rotorpy.vehicles.crazyflie_params import quad_params

        self.version = getattr(rotorpy, "__version__", None) or _dist_version("rotorpy")
        hover_speed = np.sqrt(quad_params["mass"] * 9.81 / (4 * quad_params["k_eta"]))
        init = {
            "x": np.zeros((n, 3)), "v": np.zeros((n, 3)), "q": np.tile([0, 0, 0, 1.0], (n, 1)),
            "w": np.zeros((n, 3)), "wind": np.zeros((n, 3)),
            "rotor_speeds": np.full((n, 4), hover_speed),
        }
        self.env = QuadrotorEnv(n, init, control_mode="cmd_vel", quad_params=quad_params)
        self.env.reset(seed=0)
        self.action = np.zeros((n, 3), dtype=np.float32)
        self.drones_per_copy = 1

    def step(self) -> None:
        self.env.step(self.action)

    def sync(self) -> None:
        pass


class CrazyflowPeer:
    """crazyflow's DroneReachPos-v0 vector env (JAX), hover by attitude command."""

    name = "crazyflow"
    physics = "500 Hz so_rpy, 1 step/env step"

    def __init__(self, n: int) -> None:
        import crazyflow  # noqa: F401  (registers the ids)
        import gymnasium as gym
        import jax

        self.jax = jax
        self.version = _dist_version("crazyflow") + f", jax {jax.__version__}"
        self.env = gym.make_vec("DroneReachPos-v0", num_envs=n)
        self.env.reset(seed=0)
        u = self.env.unwrapped
        mass = float(np.asarray(u.sim.data.params.mass).ravel()[0])
        self.action = np.zeros((n, 4), dtype=np.float32)
        self.action[:, 3] = mass * 9.81  # [roll, pitch, yaw, collective thrust]
        self.drones_per_copy = 1
        self._obs: Any = None

    def step(self) -> None:
        self._obs = self.env.step(self.action)[0]

    def sync(self) -> None:
        if self._obs is not None:
            self.jax.block_until_ready(self._obs["pos"])


PEERS: dict[str, Callable[[int], Any]] = {"rotorpy": RotorpyPeer, "crazyflow": CrazyflowPeer}


def _dist_version(name: str) -> str:
    from importlib.metadata import version

    return version(name)


def time_peer(peer: Any, n: int, steps: int) -> float:
    peer.sync()
    t0 = time.perf_counter()
    for _ in range(steps):
        peer.step()
    peer.sync()
    return n * steps / (time.perf_counter() - t0)


class Probe:
    """multilift timed in its own venv, on request (benchmarks/_multilift_probe.py)."""

    def __init__(self, python: str) -> None:
        here = os.path.dirname(os.path.abspath(__file__))
        self.proc = subprocess.Popen(
            [python, os.path.join(here, "_multilift_probe.py")], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, text=True, cwd=os.path.dirname(here),
        )

    def run(self, fidelity: str, n: int, steps: int) -> dict[str, float]:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        req = {"system": "acts", "fidelity": fidelity, "n": n, "steps": steps}
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("the multilift probe died (see its stderr above)")
        return json.loads(line)

    def close(self) -> None:
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        self.proc.wait(timeout=60)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--peer", choices=sorted(PEERS), default="rotorpy")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 8, 64])
    parser.add_argument("--steps", type=int, default=300, help="env step calls per repeat")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--multilift-python", default=None,
                        help="multilift's venv python, to time ACTS-v1 alternately")
    parser.add_argument("--fidelities", nargs="+",
                        default=["rigid_body", "ideal_thrust", "analytic"])
    parser.add_argument("--mujoco-max-n", type=int, default=1024,
                        help="largest N at which MuJoCo fidelities are timed")
    args = parser.parse_args()
    print(describe())
    peers = {n: PEERS[args.peer](n) for n in args.sizes}
    first = peers[args.sizes[0]]
    print(f"peer: {first.name} {first.version} ({first.physics})")
    for n, peer in peers.items():  # warm-up (JIT, caches)
        time_peer(peer, n, 20)
    probe = Probe(args.multilift_python) if args.multilift_python else None
    rates: dict[tuple[str, str, int], list[float]] = {}
    meta: dict[tuple[str, str, int], dict] = {}
    for _ in range(args.repeats):
        for n, peer in peers.items():
            rates.setdefault((first.name, "-", n), []).append(time_peer(peer, n, args.steps))
            if probe is not None:
                for fid in args.fidelities:
                    if fid != "analytic" and n > args.mujoco_max_n:
                        continue
                    ml_steps = max(args.steps, 1000 // n) if n > 1 else 4 * args.steps
                    r = probe.run(fid, n, ml_steps)
                    rates.setdefault(("multilift ACTS-v1", fid, n), []).append(
                        r["copy_steps_s"])
                    meta[("multilift ACTS-v1", fid, n)] = r
    if probe is not None:
        probe.close()
    both = ", peer and multilift alternating" if probe is not None else ""
    print(f"\nmedians of {args.repeats} repeats{both}\n")
    print("| simulator | fidelity | N copies | drones per copy | physics per env step | "
          "env (copy) steps/s | drone-steps/s | simulated s per wall s (per copy x N) | "
          "simulated drone-s per wall s |")
    print("|---|---|--:|--:|---|--:|--:|--:|--:|")
    order = sorted(rates.items(),
                   key=lambda kv: (kv[0][2], kv[0][0].startswith("multilift"), kv[0][1]))
    for (sim, fid, n), values in order:
        rate = statistics.median(values)
        if sim.startswith("multilift"):
            m = meta[(sim, fid, n)]
            drones, physics = m["drones"], f"{m['substeps']} x {m['physics_hz']:g} Hz"
            sim_s = rate * m["substeps"] / m["physics_hz"]
        else:
            drones, physics = first.drones_per_copy, first.physics
            sim_s = rate * (0.01 if first.name == "rotorpy" else 0.002)
        print(f"| {sim} | {fid} | {n:,} | {drones} | {physics} | {rate:,.0f} | "
              f"{rate * drones:,.0f} | {sim_s:,.1f} | {sim_s * drones:,.0f} |")


if __name__ == "__main__":
    main()
