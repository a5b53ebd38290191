"""The FPR's wrench observer and impedance in the simulator: what the paper's part 3 claims.

Flies the impedance controller (``multilift.controllers.fpr_impedance``) through the
benchmark runner's path (``ControllerPolicy``) and prints three Markdown tables:

1. ``fpr/external-wrench`` (a constant [3, -2, 0] N, [0, 0, 0.3] N m on the platform from
   2 s) for each observer gain K_O and both fidelities: the time the force estimate takes
   to reach 63 % of the applied force after the onset (the time constant; 1/K_O on the
   model) and the steady-state error of the force and torque estimates (mean over the
   last 2 s, relative to the applied wrench; the paper's target is within 5 %);
2. the apparent stiffness: the platform's steady displacement against the applied
   force, per axis, over K^d (matches within 10 % is the target);
3. ``fpr/contact``: the mean contact force over the second half against the desired
   5 N push, and the RMS error.

Usage::

    python benchmarks/fpr_interaction.py [--gains 2,5,10,20] [--seed 0] [--save DIR]
"""

from __future__ import annotations

import argparse
import os
import sys

import gymnasium as gym
import numpy as np

import multilift  # noqa: F401  (registers the ids)
from multilift.controllers.registry import get_controller_spec
from multilift.evaluation.episodes import run_episode
from multilift.evaluation.policies import ControllerPolicy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402
from _tables import Tables  # noqa: E402

ONSET_S = 2.0


def fly(scenario: str, fidelity: str, gains: dict, seed: int) -> dict[str, np.ndarray]:
    """Fly the impedance controller; per step the time, estimate, true wrench, position."""
    env = gym.make("multilift/FPR-v1", scenario=scenario, fidelity=fidelity)
    u = env.unwrapped
    scen_gains = u.scenario.controller_gains.get("impedance") or {}
    policy = ControllerPolicy(get_controller_spec("impedance").build(
        u.nominal_config(), {**scen_gains, **gains}), env)
    policy.reset()
    obs, _ = env.reset(seed=seed)
    out: dict[str, list] = {"t": [], "estimate": [], "true": [], "pos": []}
    while True:
        action, _ = policy.predict(obs)
        out["t"].append(float(u.measurement()["time"]))
        out["estimate"].append(policy.diagnostics()["wrench_estimate"])
        out["true"].append(u.external_wrench())
        out["pos"].append(u.physical_state()["load_pos"])
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    return {k: np.asarray(v) for k, v in out.items()}


def observer_row(run: dict[str, np.ndarray]) -> tuple[float, float, float]:
    """(t63 s, force error, torque error) of a run of fpr/external-wrench."""
    t, est, true = run["t"], run["estimate"], run["true"]
    force = true[-1]
    after = t >= ONSET_S - 1e-9
    frac = est[after, :3] @ force[:3] / (force[:3] @ force[:3])
    t63 = float(t[after][np.argmax(frac >= 1.0 - np.exp(-1.0))] - ONSET_S)
    late = est[t > t[-1] - 2.0].mean(axis=0)
    rel_f = np.linalg.norm(late[:3] - force[:3]) / np.linalg.norm(force[:3])
    rel_t = np.linalg.norm(late[3:] - force[3:]) / np.linalg.norm(force[3:])
    return t63, float(rel_f), float(rel_t)


def main(argv: list[str]) -> None:
    """Run the three experiments and print their tables (and save them with ``--save``)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--gains", default="2,5,10,20", help="observer gains K_O, 1/s")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--save", metavar="DIR",
                        help="also write the tables as DIR/table.json (for the docs)")
    args = parser.parse_args(argv)
    gains = [float(g) for g in args.gains.split(",")]
    print(describe())
    tables = Tables(argv)
    tables.table("Observer (fpr/external-wrench)",
                 ["fidelity", "K_O (1/s)", "1/K_O (s)", "t63 measured (s)", "force error",
                  "torque error"])
    stiff_run = None
    for fidelity in ("ideal_thrust", "rigid_body"):
        for k_o in gains:
            run = fly("fpr/external-wrench", fidelity, {"observer_gain": k_o}, args.seed)
            t63, rel_f, rel_t = observer_row(run)
            tables.row(fidelity, f"{k_o:g}", f"{1 / k_o:.3f}", f"{t63:.3f}",
                       f"{100 * rel_f:.2f} %", f"{100 * rel_t:.2f} %")
            if fidelity == "rigid_body" and k_o == 10.0:
                stiff_run = run
    if stiff_run is None:
        stiff_run = fly("fpr/external-wrench", "rigid_body", {}, args.seed)
    env = gym.make("multilift/FPR-v1")
    k_d = get_controller_spec("impedance").build(env.unwrapped.nominal_config(), None)._kd
    t, pos, force = stiff_run["t"], stiff_run["pos"], stiff_run["true"][-1, :3]
    disp = pos[t > t[-1] - 2.0].mean(axis=0) - pos[t < ONSET_S].mean(axis=0)
    tables.table("Apparent stiffness (rigid_body, K_O = 10)",
                 ["axis", "force (N)", "displacement (m)", "force / displacement (N/m)",
                  "K^d (N/m)", "ratio"])
    for a, name in enumerate("xy"):
        stiffness = force[a] / disp[a]
        tables.row(name, f"{force[a]:g}", f"{disp[a]:.5f}", f"{stiffness:.2f}",
                   f"{k_d[a]:g}", f"{stiffness / k_d[a]:.4f}")
    tables.table("Contact (fpr/contact, rigid_body)",
                 ["desired push (N)", "mean contact force (N)", "RMS error (N)"])
    metrics = run_episode("fpr", "impedance", "fpr/contact", args.seed).metrics
    tables.row("5", f"{metrics['mean_contact_force_n']:.4f}",
               f"{metrics['rms_contact_force_error_n']:.4f}")
    tables.save(args.save)

if __name__ == "__main__":
    main(sys.argv[1:])
