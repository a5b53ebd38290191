"""Helper of ``benchmarks/peer.py``: times multilift envs on request, in multilift's venv.

Started as a subprocess by ``peer.py --multilift-python PYTHON``; reads one JSON request
a line on stdin, ``{"system": "acts", "fidelity": "rigid_body", "n": 1, "steps": 500}``,
and answers one JSON line, ``{"copy_steps_s": ..., "drones": 3, "substeps": 6,
"physics_hz": 600}``. ``n == 1`` times ``gym.make`` (single env), ``n > 1`` the
``vector_entry_point`` vector env, both at a fixed hover action (as ``env_step.py``).
Envs are built once per configuration and kept, so only the stepping is timed.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import gymnasium as gym
import numpy as np

import multilift  # noqa: F401

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from env_step import LONG_HOVER, SYSTEMS, hover_action  # noqa: E402


def main() -> None:
    argparse.ArgumentParser(
        description="Answer peer.py's timing requests: one JSON request a line on stdin, "
                    "one JSON answer a line on stdout.").parse_args()
    envs: dict[tuple, tuple] = {}
    for line in sys.stdin:
        req = json.loads(line)
        key = (req["system"], req["fidelity"], int(req["n"]))
        env_id, level = SYSTEMS[key[0]]
        if key not in envs:
            kwargs = {"fidelity": key[1], "action_level": level, "scenario": LONG_HOVER}
            if key[2] == 1:
                env = gym.make(env_id, **kwargs)
                env.reset(seed=0)
                first = env
                action = hover_action(env)
            else:
                env = gym.make_vec(env_id, num_envs=key[2],
                                   vectorization_mode="vector_entry_point", **kwargs)
                env.reset(seed=0)
                first = env.unwrapped.envs[0]
                action = np.tile(hover_action(first), (key[2], 1))
            for _ in range(50):
                env.step(action)
            envs[key] = (env, action, first.unwrapped)
        env, action, u = envs[key]
        env.reset(seed=0)
        steps = int(req["steps"])
        t0 = time.perf_counter()
        for _ in range(steps):
            env.step(action)
        wall = time.perf_counter() - t0
        print(json.dumps({"copy_steps_s": key[2] * steps / wall, "drones": u.truth.n,
                          "substeps": u.sim.n_substeps,
                          "physics_hz": u.config.physics.rate_hz}), flush=True)


if __name__ == "__main__":
    main()
