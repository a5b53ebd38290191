"""Compiled per-substep loop of one control period: the onboard loops, then ``mj_step``.

The whole substep loop runs in numba, calling MuJoCo's C ``mj_step`` through ctypes on
the raw ``MjModel``/``MjData`` pointers (:mod:`~multilift.envs.sim.mujoco_capi`), so an
env step costs one Python call however many substeps it holds. Each substep runs every
quadrotor's onboard flight control (:func:`~multilift.envs.flight.control.onboard_step`:
action level, thrust cone, attitude loop and rotor allocation, momentum observer), then
steps the physics.

A quadrotor on a ball joint (the FPR's legs) is read from its onboard sensors, which
MuJoCo computes in the position and velocity stages: then each substep runs ``mj_step2``
after the onboard loops and ``mj_step1`` after it, so the sensors always hold the present
state (``mj_step1`` + ``mj_step2`` is ``mj_step``; the period starts after ``mj_forward``
or the previous period's ``mj_step1``).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from multilift.envs.flight.control import onboard_step
from multilift.envs.sim.mujoco_capi import as_void_pointer, mj_step, mj_step1, mj_step2


@nb.njit(cache=True)
def run_substeps(
    model_ptr: int, data_ptr: int, n_substeps: int, level: int, rigid: bool,
    command: np.ndarray, bias: np.ndarray, params: np.ndarray, mixer_inv: np.ndarray,
    adr: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray,
    observer: np.ndarray, dt: float, gravity: float, saturated: np.ndarray,
    sensordata: np.ndarray, sens: np.ndarray,
) -> None:
    """Run ``n_substeps`` physics steps with the onboard loops of every quadrotor.

    Args:
        model_ptr: ``MjModel._address``.
        data_ptr: ``MjData._address``.
        n_substeps: Physics steps to run.
        level: Action level code (:data:`~multilift.envs.flight.control.LEVEL_CODE`, or
            :data:`~multilift.envs.flight.control.VELOCITY_YAW_RATE`).
        rigid: True for ``rigid_body``, False for ``ideal_thrust``.
        command: Physical command (n, 3), or (n, 4): rotor thrusts for ``rotor``, v* and
            the yaw rate r* (rad/s) for :data:`~multilift.envs.flight.control.VELOCITY_YAW_RATE`.
        bias: Additive low-level disturbance force (n, 3), N.
        params: Per-quadrotor parameters (n, ``control.N_PARAMS``:
            :func:`~multilift.envs.flight.control.quadrotor_params`).
        mixer_inv: Inverse allocation matrix (4, 4).
        adr: Per-quadrotor addresses (n, 3): qpos, qvel and ctrl start.
        qpos: ``MjData.qpos`` (a view; written by mj_step).
        qvel: ``MjData.qvel``.
        ctrl: ``MjData.ctrl`` (written here).
        observer: Momentum-observer state (n, 9): m v_0, integral, estimate r.
        dt: Physics timestep, s.
        gravity: Gravity magnitude, m/s^2.
        saturated: Per-quadrotor flags (n,), set when any limit clipped a command.
        sensordata: ``MjData.sensordata``.
        sens: Per-quadrotor sensordata addresses (n, 4) of the onboard sensors (position,
            quaternion, linear velocity, gyro) of ball-mounted quadrotors; -1 for a free
            joint (read from qpos and qvel).
    """
    fd, rot = np.empty(3), np.empty((3, 3))
    sensed = False
    for i in range(command.shape[0]):
        sensed = sensed or sens[i, 0] >= 0
    for _ in range(n_substeps):
        for i in range(command.shape[0]):
            onboard_step(i, level, rigid, command, bias, params, mixer_inv, adr, qpos, qvel,
                         ctrl, observer, dt, gravity, saturated, fd, rot, sensordata, sens)
        if sensed:  # integrate, then bring the sensors to the new state
            mj_step2(model_ptr, data_ptr)
            mj_step1(model_ptr, data_ptr)
        else:
            mj_step(model_ptr, data_ptr)


@nb.njit(cache=True, parallel=True)
def run_substeps_batch(
    model_ptr: int, data_ptrs: np.ndarray, field_ptrs: np.ndarray, sizes: np.ndarray,
    n_substeps: int, level: int, rigid: bool, command: np.ndarray, bias: np.ndarray,
    params: np.ndarray, mixer_inv: np.ndarray, adr: np.ndarray, observer: np.ndarray,
    dt: float, gravity: float, saturated: np.ndarray, sens: np.ndarray,
) -> None:
    """:func:`run_substeps` for a batch of MjData of one model, in parallel threads.

    Each copy runs its whole control period in one thread; the result is bit-identical
    to stepping each copy with :func:`run_substeps`. (The envs' batched path steps
    through :mod:`multilift.envs.core.step_kernel`, which also computes the post-step; this is
    the simulation alone, for systems without an env.)

    Args:
        model_ptr: ``MjModel._address`` (shared, read-only).
        data_ptrs: ``MjData._address`` of each copy (N,).
        field_ptrs: Addresses of each copy's qpos, qvel, ctrl and sensordata arrays (N, 4).
        sizes: nq, nv, nu, nsensordata.
        n_substeps: As in :func:`run_substeps`.
        level: As in :func:`run_substeps`.
        rigid: As in :func:`run_substeps`.
        command: Physical commands (N, n, 3 or 4).
        bias: Low-level disturbance forces (N, n, 3), N.
        params: As in :func:`run_substeps` (shared by the copies).
        mixer_inv: As in :func:`run_substeps`.
        adr: As in :func:`run_substeps` (the same in every copy).
        observer: Momentum-observer states (N, n, 9).
        dt: Physics timestep, s.
        gravity: Gravity magnitude, m/s^2.
        saturated: Per-copy, per-quadrotor flags (N, n).
        sens: As in :func:`run_substeps`.
    """
    for e in nb.prange(data_ptrs.shape[0]):
        qpos = nb.carray(as_void_pointer(field_ptrs[e, 0]), (sizes[0],), np.float64)
        qvel = nb.carray(as_void_pointer(field_ptrs[e, 1]), (sizes[1],), np.float64)
        ctrl = nb.carray(as_void_pointer(field_ptrs[e, 2]), (sizes[2],), np.float64)
        sensordata = nb.carray(as_void_pointer(field_ptrs[e, 3]), (sizes[3],), np.float64)
        run_substeps(model_ptr, data_ptrs[e], n_substeps, level, rigid, command[e], bias[e],
                     params, mixer_inv, adr, qpos, qvel, ctrl, observer[e], dt, gravity,
                     saturated[e], sensordata, sens)
