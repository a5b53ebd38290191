"""Cost growth with team size n and batch size N, beside raw MuJoCo on the same model.

Teams of n = 3, 4, 6, 10 quadrotors (ACTS quadrotors, 1.05 kg, 18 N), each on one 1 m
cable (1.51 m for n = 10, so that neighbours start 0.6 m apart) to a point-mass load of
0.65 n / 3 kg (so each vehicle carries what an ACTS one does), are built programmatically
as ``PositionsHome`` configs: quadrotors on a cone of half-angle 40 deg around the load
(azimuths 360 i / n deg). Each is simulated through
:class:`multilift.envs.sim.simulation.CableSimulation` directly (no env, no Python per
substep) at the ``thrust_vector`` level, 100 Hz control (6 physics substeps at 600 Hz),
holding the static hover thrusts of :class:`CableSystemModel` (minimum-norm tensions),
``rigid_body`` quadrotors started in their trim attitude.

Single copy (N = 1): ``sim.step(command)`` (the compiled onboard loops + 6 ``mj_step``)
against ``mujoco.mj_step(model, raw, nstep=6)`` on a second ``MjData`` of the same model,
interleaved in chunks of ``--chunk`` control steps, the raw copy taking the sim's state
before each chunk (``mj_copyData``, untimed).

Batch (N > 1): N copies stepped by
:func:`~multilift.envs.sim.onboard.run_substeps_batch` (numba ``prange``, as
``envs/vector_env.py`` binds them) against ``mujoco.batch.Batch(model, N, nthread,
persistent=True).step(nstep=6)`` with the same threads, the batch taking the copies'
``qpos``, ``qvel``, ``ctrl``, ``time`` and ``qacc_warmstart`` before each chunk.

Reported (medians over ``--repeats``): µs per control step of one copy, µs per
quadrotor-substep (control step / (n x 6)), the same for raw MuJoCo, and raw/ours
(1 = no overhead over the physics).

A second table gives the cost of a reset per team, ``CableSimulation.reset`` (state,
trim attitudes, ``mj_forward``) beside one ``mj_step(nstep=6)``, and the compiled
capacity margin of the hover state (:func:`~multilift.envs.models.wrench.system.packed_margin`,
what ``compute_capacity_margin=True`` adds to a step; hyperplane shifting over the
n (n - 1) / 2 facet normals). The env classes (``ACTS-v1``: n = 3 only, its model is the
paper's three-cable ACTS) are timed by ``env_step.py``; a third table gives their
``env.reset()`` beside ``env.step``.

Usage::

    python benchmarks/scaling.py [--teams 3 4 6] [--batch-sizes 1 8 64]
        [--fidelities rigid_body ideal_thrust] [--steps 400] [--repeats 5] [--save DIR]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable

import mujoco
import numba
import numpy as np
from mujoco.batch import Batch

from multilift.configs.files import packaged_config
from multilift.configs.schema import SystemConfig
from multilift.envs.core.env_episode import trim_quaternion
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.sim import onboard
from multilift.envs.sim.simulation import CableSimulation

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402
from _tables import Tables  # noqa: E402

CONTROL_RATE_HZ = 100.0
CONE_DEG = 40.0
CABLE_M = 1.0
GAP_M = 0.6  # least distance between neighbouring quadrotors at home (2 radii + 0.1 m)


def cable_length(n: int) -> float:
    """1 m, or longer where n quadrotors on the 40 deg cone would be closer than GAP_M."""
    return max(CABLE_M, GAP_M / (2.0 * np.sin(np.pi / n) * np.sin(np.deg2rad(CONE_DEG))))
LOAD_POS = np.array([0.0, 0.0, 1.0])
SYNC_FIELDS = ("qpos", "qvel", "ctrl", "qacc_warmstart")


def team_config(n: int) -> SystemConfig:
    """n ACTS quadrotors, one cable each, point-mass load, home given as positions."""
    data = packaged_config("acts")
    theta = np.deg2rad(CONE_DEG)
    az = 2 * np.pi * np.arange(n) / n
    quads = LOAD_POS + cable_length(n) * np.stack(
        [np.sin(theta) * np.cos(az), np.sin(theta) * np.sin(az), np.full(n, np.cos(theta))], 1
    )
    data.update(
        name=f"team{n}",
        n_quadrotors=n,
        load={**data["load"], "mass": 0.65 * n / 3},
        cables=[{"quadrotor": i, "length": cable_length(n)} for i in range(n)],
        home={"kind": "positions", "load_position": LOAD_POS.tolist(),
              "quad_positions": [q.tolist() for q in quads]},
    )
    return SystemConfig.model_validate(data)


def hover(cfg: SystemConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quadrotor positions, trim quaternions and static thrust vectors (n, 3) of home."""
    quads = np.array(cfg.home.quad_positions)
    model = CableSystemModel.from_config(cfg)
    u = model.cable_directions(quads, LOAD_POS)
    thrust = model.thrust_vectors(model.static_tensions(u), u)
    return quads, np.stack([trim_quaternion(f) for f in thrust]), thrust


def make_sim(cfg: SystemConfig, fidelity: str) -> tuple[CableSimulation, np.ndarray]:
    quads, quats, thrust = hover(cfg)
    sim = CableSimulation(cfg, quads, LOAD_POS, np.array([1.0, 0, 0, 0]), fidelity=fidelity,
                          action_level="thrust_vector", control_rate_hz=CONTROL_RATE_HZ)
    sim.reset(quads, LOAD_POS, quad_quats=quats if fidelity == "rigid_body" else None)
    return sim, thrust


def single(cfg: SystemConfig, fidelity: str, steps: int, repeats: int, chunk: int
           ) -> tuple[float, float]:
    """Median µs per control step: ours, raw."""
    sim, thrust = make_sim(cfg, fidelity)
    model, nsub = sim.model, sim.n_substeps
    raw = mujoco.MjData(model)
    ours_us, raw_us = [], []
    for rep in range(repeats + 1):
        quads, quats, _ = hover(cfg)
        sim.reset(quads, LOAD_POS, quad_quats=quats if fidelity == "rigid_body" else None)
        sim.step(thrust)
        t_ours = t_raw = 0.0
        done = 0
        while done < steps:
            k = min(chunk, steps - done)
            mujoco.mj_copyData(raw, model, sim.data)
            t0 = time.perf_counter()
            for _ in range(k):
                sim.step(thrust)
            t1 = time.perf_counter()
            for _ in range(k):
                mujoco.mj_step(model, raw, nstep=nsub)
            t2 = time.perf_counter()
            t_ours += t1 - t0
            t_raw += t2 - t1
            done += k
        if not np.all(np.isfinite(sim.data.qpos)) or sim.physical_state()["load_pos"][2] < 0.5:
            raise RuntimeError(f"team of {cfg.n_quadrotors} fell or diverged while hovering")
        if rep:  # the first pass is a warm-up
            ours_us.append(1e6 * t_ours / steps)
            raw_us.append(1e6 * t_raw / steps)
    return statistics.median(ours_us), statistics.median(raw_us)


def batched(cfg: SystemConfig, fidelity: str, nbatch: int, steps: int, repeats: int,
            chunk: int, nthread: int) -> tuple[float, float]:
    """Median µs per copy per control step: run_substeps_batch, raw Batch."""
    made = [make_sim(cfg, fidelity) for _ in range(nbatch)]
    sims = [s for s, _ in made]
    thrust = made[0][1]
    s0 = sims[0]
    model, nsub, n = s0.model, s0.n_substeps, s0.n
    command = np.tile(thrust, (nbatch, 1, 1))
    bias = np.zeros((nbatch, n, 3))
    observer = np.stack([s._observer for s in sims])
    saturated = np.zeros((nbatch, n), dtype=np.bool_)
    data_ptrs = np.array([s.data._address for s in sims], dtype=np.int64)
    field_ptrs = np.array([[s.data.qpos.ctypes.data, s.data.qvel.ctypes.data,
                            s.data.ctrl.ctypes.data, s.data.sensordata.ctypes.data]
                           for s in sims], dtype=np.int64)
    sizes = np.array([model.nq, model.nv, model.nu, model.nsensordata], dtype=np.int64)

    def ours() -> None:
        onboard.run_substeps_batch(
            model._address, data_ptrs, field_ptrs, sizes, nsub, s0._level_code,
            fidelity == "rigid_body", command, bias, s0._params, s0._mixer_inv, s0._adr,
            observer, s0.timestep, cfg.physics.gravity, saturated, s0.layout.quad_sensors,
        )

    batch = Batch(model, nsim=nbatch, nthread=nthread, persistent=True)
    bound = {f: batch.bind(f) for f in SYNC_FIELDS}
    btime = batch.bind("time")
    ours_us, raw_us = [], []
    for rep in range(repeats + 1):
        quads, quats, _ = hover(cfg)
        for s in sims:
            s.reset(quads, LOAD_POS, quad_quats=quats if fidelity == "rigid_body" else None)
        observer[:] = 0.0
        observer[:, :, 0:3] = cfg.quadrotor.mass * np.stack(
            [s.physical_state()["quad_vel"] for s in sims])
        ours()
        t_ours = t_raw = 0.0
        done = 0
        while done < steps:
            k = min(chunk, steps - done)
            for f, arr in bound.items():
                arr[:] = np.stack([getattr(s.data, f) for s in sims])
            btime[:] = s0.data.time
            t0 = time.perf_counter()
            for _ in range(k):
                ours()
            t1 = time.perf_counter()
            for _ in range(k):
                batch.step(nstep=nsub)
            t2 = time.perf_counter()
            t_ours += t1 - t0
            t_raw += t2 - t1
            done += k
        for s in sims:
            if not np.all(np.isfinite(s.data.qpos)) or s.physical_state()["load_pos"][2] < 0.5:
                raise RuntimeError(f"a team of {n} fell or diverged while hovering")
        if rep:
            ours_us.append(1e6 * t_ours / (steps * nbatch))
            raw_us.append(1e6 * t_raw / (steps * nbatch))
    return statistics.median(ours_us), statistics.median(raw_us)


def _median_us(fn: Callable[[], object], number: int, repeats: int) -> float:
    """Median over ``repeats`` of the mean µs of ``number`` calls of fn."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append(1e6 * (time.perf_counter() - t0) / number)
    return statistics.median(times)


def reset_cost(cfg: SystemConfig, fidelity: str, repeats: int) -> dict[str, float]:
    """µs per CableSimulation.reset, per raw mj_step(nstep=6), per compiled gamma."""
    from multilift.envs.models.wrench.system import pack_model, packed_margin

    sim, _ = make_sim(cfg, fidelity)
    quads, quats, _ = hover(cfg)
    raw = mujoco.MjData(sim.model)
    mujoco.mj_copyData(raw, sim.model, sim.data)
    floats, ints = pack_model(CableSystemModel.from_config(cfg))
    zero, eye = np.zeros(3), np.eye(3)
    rot_quats = quats if fidelity == "rigid_body" else None
    return {
        "reset": _median_us(lambda: sim.reset(quads, LOAD_POS, quad_quats=rot_quats), 50,
                            repeats),
        "raw": _median_us(lambda: mujoco.mj_step(sim.model, raw, nstep=sim.n_substeps), 50,
                          repeats),
        "margin": _median_us(lambda: packed_margin(floats, ints, quads, LOAD_POS, eye, zero),
                             2000, repeats),
    }


def env_reset_cost(env_id: str, fidelity: str, repeats: int) -> dict[str, float]:
    """µs per env.reset() and per env.step() (zero action) of a registered env."""
    import gymnasium as gym

    import multilift  # noqa: F401

    env = gym.make(env_id, fidelity=fidelity, control_rate_hz=CONTROL_RATE_HZ)
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    seeds = iter(range(10**6))
    out = {"reset": _median_us(lambda: env.reset(seed=next(seeds)), 20, repeats)}

    def step() -> None:
        _, _, terminated, truncated, _ = env.step(zero)
        if terminated or truncated:
            env.reset()

    out["step"] = _median_us(step, 100, repeats)
    env.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--teams", type=int, nargs="+", default=[3, 4, 6, 10])
    parser.add_argument("--batch-sizes", type=int, nargs="+", default=[1, 8, 64])
    parser.add_argument("--fidelities", nargs="+", choices=["rigid_body", "ideal_thrust"],
                        default=["rigid_body", "ideal_thrust"])
    parser.add_argument("--steps", type=int, default=400, help="control steps per repeat")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--chunk", type=int, default=50)
    parser.add_argument("--save", metavar="DIR",
                        help="also write the tables as DIR/table.json (for the docs)")
    args = parser.parse_args()
    print(describe())
    tables = Tables(sys.argv[1:])
    nthread = numba.config.NUMBA_NUM_THREADS
    tables.table(f"CableSimulation, thrust_vector, {CONTROL_RATE_HZ:g} Hz (6 substeps at "
                 f"600 Hz), static hover thrusts; medians of {args.repeats} x {args.steps} "
                 f"control steps; batches on {nthread} threads (numba prange vs "
                 "mujoco.batch.Batch)",
                 ["n quads", "fidelity", "nv", "N copies", "µs / control step (per copy)",
                  "µs / quad-substep", "raw MuJoCo µs / control step", "raw µs / quad-substep",
                  "raw/ours", "copy-steps/s", "quad-steps/s"])
    for fidelity in args.fidelities:
        for n in args.teams:
            cfg = team_config(n)
            nv = make_sim(cfg, fidelity)[0].model.nv
            for nbatch in args.batch_sizes:
                if nbatch == 1:
                    ours, raw = single(cfg, fidelity, args.steps, args.repeats, args.chunk)
                else:
                    steps = max(args.steps // max(nbatch // 8, 1), 20)
                    ours, raw = batched(cfg, fidelity, nbatch, steps, args.repeats,
                                        args.chunk, nthread)
                per = n * 6
                tables.row(str(n), fidelity, str(nv), str(nbatch), f"{ours:.1f}",
                           f"{ours / per:.2f}", f"{raw:.1f}", f"{raw / per:.2f}",
                           f"{raw / ours:.2f}", f"{1e6 / ours:.0f}", f"{n * 1e6 / ours:.0f}")
    tables.table("Resets and the compiled capacity margin per team",
                 ["n quads", "fidelity", "µs / sim.reset", "µs / raw mj_step(nstep=6)",
                  "reset / step", "µs / compiled capacity margin"])
    for fidelity in args.fidelities:
        for n in args.teams:
            r = reset_cost(team_config(n), fidelity, args.repeats)
            tables.row(str(n), fidelity, f"{r['reset']:.1f}", f"{r['raw']:.1f}",
                       f"{r['reset'] / r['raw']:.2f}", f"{r['margin']:.2f}")
    tables.table("The envs' reset() against their step()",
                 ["env", "fidelity", "µs / env.reset()", "µs / env.step()", "reset / step"])
    for env_id in ("multilift/ACTS-v1", "multilift/FlyCrane-v1"):
        for fidelity in args.fidelities:
            r = env_reset_cost(env_id, fidelity, args.repeats)
            tables.row(env_id, fidelity, f"{r['reset']:.0f}", f"{r['step']:.0f}",
                       f"{r['reset'] / r['step']:.1f}")
    tables.save(args.save)


if __name__ == "__main__":
    main()
