"""The compiled step's MuJoCo calls against plain ``mujoco.mj_step``, and its guards.

The env's step runs the onboard loops and MuJoCo's C ``mj_step`` from numba on raw
``MjModel``/``MjData`` pointers (:mod:`multilift.envs.sim.mujoco_capi`). Here a copy of
the env's MjData is stepped through the Python bindings instead: per physics step, the
onboard loop's ``ctrl`` (the same numba ``onboard_step``, called from Python on the copy's
arrays, with the command the kernel held), then ``mujoco.mj_step(model, copy)``. Both run
the same C function on the same bytes, single-threaded, so the result must be bit-exact:
any difference means a wrong pointer, a missed field, a wrong timestep or step count, or
a call that does not do what ``mj_step`` does. The kernel's state row is then compared
with the same MjData read through MuJoCo's own named accessors and kinematics.
"""

import copy

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import multilift  # noqa: F401
from multilift.envs.flight import control, state_row

#: Disturbances from t = 0 (xfrc_applied and the low-level bias) and a delayed, sampled
#: mocap (sensor histories), so that every part of MjData the step touches is exercised.
SCENARIO = {"base": "hover",
            "disturbance": {"low_level_force_n": [0.3, -0.2, 0.1], "quad_force_n": [0.1, 0.0, 0.05],
                            "load_force_n": [0.0, 0.2, 0.0], "start_time_s": 0.0},
            "measurement": {"rate_hz": 120.0, "latency_s": 0.005}}
SYSTEMS = ("multilift/ACTS-v1", "multilift/FlyCrane-v1", "multilift/CableTeam-v1")
CASES = [(env_id, fidelity, level) for env_id in SYSTEMS
         for fidelity in ("rigid_body", "ideal_thrust") for level in control.LEVELS
         if not (level == "rotor" and fidelity == "ideal_thrust")]
#: MjData fields that must match bit for bit after each control period.
FIELDS = ("qpos", "qvel", "act", "ctrl", "qacc", "qacc_warmstart", "sensordata",
          "actuator_force", "xfrc_applied", "efc_force")


def copy_data(model, data):
    out = mujoco.MjData(model)
    mujoco.mj_copyData(out, model, data)
    return out


def reference_period(u, e, d, observer, saturated):
    """One control period of copy e on MjData ``d`` with plain ``mujoco.mj_step``."""
    sim, kern = u.sim, u._kernel
    command, bias = kern.command[e].copy(), kern.bias[e].copy()
    fd, rot = np.empty(3), np.empty((3, 3))
    saturated[:] = False
    for _ in range(sim.n_substeps):
        for i in range(sim.n):
            control.onboard_step(i, sim._level_code, sim.fidelity == "rigid_body", command, bias,
                                 sim._params, sim._mixer_inv, sim.layout.adr, d.qpos, d.qvel,
                                 d.ctrl, observer, u.model.opt.timestep,
                                 u.config.physics.gravity, saturated, fd, rot, d.sensordata,
                                 sim.layout.quad_sensors)
        mujoco.mj_step(u.model, d)


def numpy_state(u, d):
    """The state-row quantities of MjData ``d``, read with MuJoCo's named accessors.

    Positions and orientations from the kinematics of a forwarded copy (``d`` after
    ``mj_step`` holds the kinematics of the step's start), velocities from
    ``mj_objectVelocity``; the tensions and thrusts from the constraint and actuator
    forces of ``d``'s last step, as the kernel reads them.
    """
    m, names, n = u.model, u.sim.names, u.sim.n
    probe = copy_data(m, d)
    mujoco.mj_forward(m, probe)
    vel = np.zeros(6)

    def body_state(name):
        bid = m.body(name).id
        mujoco.mj_objectVelocity(m, probe, mujoco.mjtObj.mjOBJ_BODY, bid, vel, 0)
        lin = vel[3:].copy()
        mujoco.mj_objectVelocity(m, probe, mujoco.mjtObj.mjOBJ_BODY, bid, vel, 1)
        return probe.xpos[bid].copy(), lin, probe.xquat[bid].copy(), vel[:3].copy()

    quads = [body_state(names.quad(i)) for i in range(n)]
    load = body_state("load")
    tension = []
    for j in range(u.sim.m):
        tendon = m.tendon(names.cable(j)).id
        rows = (d.efc_type == mujoco.mjtConstraint.mjCNSTR_LIMIT_TENDON) & (d.efc_id == tendon)
        tension.append(abs(d.efc_force[: d.nefc][rows[: d.nefc]].sum()))
    if u.fidelity == "rigid_body":
        thrust = [sum(d.actuator(names.rotor(i, k)).force[0] for k in range(4))
                  * d.xmat[m.body(names.quad(i)).id].reshape(3, 3)[:, 2] for i in range(n)]
    else:
        thrust = [[d.actuator(f"{names.quad(i)}/f{a}").force[0] for a in "xyz"]
                  for i in range(n)]
    return {"time": np.array(d.time), "quad_pos": np.array([q[0] for q in quads]),
            "quad_vel": np.array([q[1] for q in quads]),
            "quad_quat": np.array([q[2] for q in quads]),
            "quad_omega": np.array([q[3] for q in quads]), "load_pos": load[0],
            "load_vel": load[1], "load_quat": load[2], "load_omega": load[3],
            "cable_tension": np.array(tension), "thrust": np.array(thrust)}


def assert_state_row_matches(u, e, d, taut=True):
    kern = u._kernel
    row = state_row.split_row(kern.state[e], u.sim.n, u.sim.m)
    assert set(row) == set(state_row.STATE_KEYS)
    for key, value in u.physical_state().items():  # the simulation's reader, same arrays
        np.testing.assert_array_equal(value, row[key], err_msg=key)
    expected = numpy_state(u, d)
    assert row["time"] == d.time
    for key in ("quad_pos", "load_pos", "quad_quat", "load_quat"):  # normalised, 1 ulp
        np.testing.assert_allclose(row[key], expected[key], rtol=0, atol=1e-12, err_msg=key)
    for key in ("quad_vel", "load_vel", "quad_omega", "load_omega"):  # other arithmetic
        np.testing.assert_allclose(row[key], expected[key], rtol=1e-9, atol=1e-11, err_msg=key)
    for key in ("cable_tension", "thrust"):
        np.testing.assert_allclose(row[key], expected[key], rtol=1e-13, atol=1e-13,
                                   err_msg=key)
    assert not taut or np.any(row["cable_tension"] > 0), "some cable should pull near hover"


def check_periods(env_step, envs, n_periods, rng):
    """Step the env(s) ``n_periods`` times; after each, compare every copy with its
    plain-``mj_step`` twin."""
    twins = [copy_data(u.model, u.data) for u in envs]
    observers = [u._kernel.observer[u._k].copy() for u in envs]
    saturated = [u._kernel.saturated[u._k].copy() for u in envs]
    width = envs[0].action_space.shape[0]
    for period in range(n_periods):
        actions = np.clip(0.4 * rng.standard_normal((len(envs), width)), -1.2, 1.2)
        env_step(actions)
        for c, (u, d, obs, sat) in enumerate(zip(envs, twins, observers, saturated,
                                                 strict=True)):
            kern, e = u._kernel, u._k
            a = np.clip(actions[c].astype(np.float32).astype(float), -1, 1)
            np.testing.assert_allclose(kern.command[e], u.action_map.to_physical(a),
                                       rtol=1e-15, atol=1e-12)
            d.xfrc_applied[:] = u.data.xfrc_applied  # set by the env when the wind starts
            reference_period(u, e, d, obs, sat)
            assert d.time == u.data.time and d.time > 0
            for name in FIELDS:
                np.testing.assert_array_equal(getattr(u.data, name), getattr(d, name),
                                              err_msg=f"{name} after period {period}")
            np.testing.assert_array_equal(kern.observer[e], obs)
            np.testing.assert_array_equal(kern.saturated[e], sat)
            assert_state_row_matches(u, e, d)
    return twins


@pytest.mark.parametrize(("env_id", "fidelity", "level"), CASES)
def test_compiled_step_equals_mj_step(env_id, fidelity, level):
    env = gym.make(env_id, fidelity=fidelity, action_level=level, scenario=SCENARIO)
    u = env.unwrapped
    env.reset(seed=7)
    assert u.sim.n_substeps > 1 and np.all(u.sim.bias_force == 0)  # wind not yet on
    assert_state_row_matches(u, 0, u.data, taut=False)  # the reset's readout (no step)
    twins = check_periods(lambda a: env.step(a[0].astype(np.float32)), [u], 4,
                          np.random.default_rng(1))
    assert np.any(u.sim.bias_force != 0) and np.any(u.data.xfrc_applied != 0)
    assert np.any(twins[0].ctrl != 0)
    env.close()


@pytest.mark.parametrize("env_id", SYSTEMS)
def test_batched_compiled_step_equals_mj_step(env_id):
    """The batch's threaded path (``step_copies_parallel``) steps each copy the same way."""
    vec = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point",
                       scenario=SCENARIO)
    envs = vec.unwrapped.envs
    vec.reset(seed=11)
    check_periods(lambda a: vec.step(a.astype(np.float32)), envs, 3,
                  np.random.default_rng(2))
    assert len({u.data.qpos.tobytes() for u in envs}) == 3  # three different episodes
    vec.close()


# ---------------------------------------------------------------- guards
def _single():
    env = gym.make("multilift/ACTS-v1", scenario="acts/hover")
    env.reset(seed=0)
    return env, env.unwrapped


def test_changed_timestep_raises_on_step_and_reset():
    env, u = _single()
    zero = np.zeros(env.action_space.shape, np.float32)
    env.step(zero)
    dt = u.model.opt.timestep
    u.model.opt.timestep = 0.5 * dt
    time = u.data.time
    with pytest.raises(RuntimeError, match="timestep changed"):
        env.step(zero)
    assert u.data.time == time  # nothing was stepped
    with pytest.raises(RuntimeError, match="timestep changed"):
        env.reset(seed=0)
    u.model.opt.timestep = dt  # back as built: steps again
    env.reset(seed=0)
    env.step(zero)


def test_rebound_data_raises_on_step_and_reset():
    env, u = _single()
    zero = np.zeros(env.action_space.shape, np.float32)
    old = u.sim.data
    u.sim.data = copy_data(u.model, old)
    with pytest.raises(RuntimeError, match="sim.data was rebound"):
        env.step(zero)
    with pytest.raises(RuntimeError, match="sim.data was rebound"):
        env.reset(seed=0)
    u.sim.data = old
    env.step(zero)
    u.sim.model = copy.deepcopy(u.sim.model)
    with pytest.raises(RuntimeError, match="sim.model was rebound"):
        env.step(zero)


@pytest.mark.parametrize("change", ["timestep", "data"])
def test_batch_checks_every_copy(change):
    vec = gym.make_vec("multilift/ACTS-v1", num_envs=3, vectorization_mode="vector_entry_point",
                       scenario="acts/hover")
    envs = vec.unwrapped.envs
    vec.reset(seed=0)
    zeros = np.zeros((3,) + envs[0].action_space.shape, np.float32)
    vec.step(zeros)
    if change == "timestep":
        envs[2].model.opt.timestep *= 2.0
    else:
        envs[2].sim.data = copy_data(envs[2].model, envs[2].data)
    with pytest.raises(RuntimeError, match="timestep changed" if change == "timestep"
                       else "sim.data was rebound"):
        vec.step(zeros)
    envs[0].reset(seed=1)  # a copy's own reset checks that copy only
    with pytest.raises(RuntimeError):
        envs[2].reset(seed=1)
    vec.close()
