"""The formation's compiled post-step gives the numpy model's numbers, bit for bit, in flight.

The kernel (:mod:`multilift.envs.systems.formation_kernel`) replaced a numpy post-step
built on :mod:`multilift.envs.models.bearing` and ``kernel_projection_error``; the
controllers still use those functions, so the two must agree exactly: each step of a
flown episode compares the env's compiled bearings, ranges, field of view, errors,
separations, observation and reward with the numpy functions on the same true state.
"""

import numpy as np
import pytest

import multilift  # noqa: F401 - registers the ids
from multilift.envs.models import bearing as bm
from multilift.envs.models.formation import kernel_projection_error
from multilift.envs.models.numpy_order import pairwise_sum
from multilift.envs.sim.formation_sim import FormationReadout
from multilift.envs.systems.formation import BearingFormationEnv

pytestmark = pytest.mark.integration

#: Noise-free (so the measurement is computable from the true state), camera cones,
#: obstacles and a manoeuvre from the first second; a larger team on the cyclic graph.
SCENARIOS = {
    "obstacle": {"base": "formation/obstacle",
                 "sensing": {"bearing_noise_deg": 0.0, "range_noise_m": 0.0},
                 "task": {"duration_s": 2.0, "manoeuvre": {
                     "start_time_s": 0.5, "velocity": [0.4, 0.1, 0.0],
                     "yaw_rate_deg_s": 8.0, "scale_rate": 0.02}}},
    "n12": {"base": "formation/converge-n8", "n_agents": 12,
            "sensing": {"bearing_noise_deg": 0.0, "range_noise_m": 0.0},
            "task": {"duration_s": 1.5}},
}


def _numpy_post_step(env, action):
    """The numbers the numpy post-step computes from the env's true state."""
    st, model, cfg = env.physical_state(), env.formation, env.config
    pos, yaw = st["quad_pos"], st["yaw"]
    beta = bm.bearings(pos, yaw, model.edges)
    seen = bm.in_field_of_view(beta, model.fov_half_angle)
    err = bm.rms_bearing_error(beta, model.desired_bearings)
    e_m = kernel_projection_error(pos, st["quad_vel"], st["quad_omega"][:, 2],
                                  env.reference())
    gaps = np.linalg.norm(pos[:, None] - pos[None], axis=-1) + np.diag(np.full(env.n, np.inf))
    w, wd = env._reward_weights, env.reward_widths
    effort = float(np.sum(action * action)) / env.n
    reward = (w["alive"] + w["bearing"] * np.exp(-(err / wd["bearing"]) ** 2)
              + w["manoeuvre"] * np.exp(-(e_m / wd["manoeuvre_m_s"]) ** 2)
              + w["effort"] * np.exp(-effort / wd["effort"]))
    vel_f = env.reference().velocity
    own = np.concatenate([st["quad_vel"] / cfg.quadrotor.max_velocity,
                          np.cos(yaw)[:, None], np.sin(yaw)[:, None],
                          (pos - env.reference_point()) / cfg.task.max_distance_m,
                          np.tile(vel_f / cfg.quadrotor.max_velocity, (env.n, 1))], axis=1)
    return {"bearings": beta, "ranges": bm.edge_distances(pos, model.edges), "seen": seen,
            "bearing_error": err, "manoeuvre_error": e_m, "min_distance_m": gaps.min(),
            "reward": reward, "own": own}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_compiled_post_step_equals_the_numpy_model(name):
    env = BearingFormationEnv(scenario=SCENARIOS[name])
    env.reset(seed=2)
    rng = np.random.default_rng(1)
    steps = moved = 0
    for _ in range(40):
        action = rng.uniform(-1.0, 1.0, env.action_space.shape)
        obs, reward, terminated, truncated, info = env.step(action)
        want, st = _numpy_post_step(env, action), env.physical_state()
        np.testing.assert_array_equal(st["bearings"], want["bearings"])
        np.testing.assert_array_equal(st["ranges"], want["ranges"])
        np.testing.assert_array_equal(env.measurement()["visible"], want["seen"])
        assert info["out_of_view"] == int(np.sum(~want["seen"]))
        for key in ("bearing_error", "manoeuvre_error", "min_distance_m"):
            assert info[key] == want[key], key
        assert reward == want["reward"]
        own = obs.reshape(env.n, env.agent_width)[:, :11]
        bound = env.agent_observation_space.high[:11]
        np.testing.assert_array_equal(own, np.clip(want["own"], -bound, bound).astype(
            np.float32))
        moved += info["manoeuvre_error"] > 0.0
        steps += 1
        if terminated or truncated:
            break
    assert steps >= 20 and moved >= steps // 2


def test_pairwise_sum_adds_as_numpy_does():
    rng = np.random.default_rng(0)
    for n in (0, 1, 7, 8, 9, 16, 127, 128, 129, 300, 720, 2049):
        x = rng.normal(size=n) * 10.0 ** rng.uniform(-4, 4, n)
        assert pairwise_sum(x, 0, n) == np.sum(x), n


def test_compiled_readout_equals_the_simulations_numpy_state():
    env = BearingFormationEnv(scenario="formation/obstacle")
    env.reset(seed=0)
    readout = FormationReadout([env.sim])
    down = np.zeros(env.action_space.shape)
    down[2::4] = -1.0  # every agent dives: the episode ends on the floor
    rng = np.random.default_rng(0)
    for k in range(200):
        action = rng.uniform(-1, 1, down.shape) if k < 5 else down
        *_, terminated, truncated, info = env.step(action)
        readout.read(np.zeros(1, dtype=np.int64))
        st = env.sim.physical_state()
        for key, got in (("time", readout.time[0]), ("quad_pos", readout.pos[0]),
                         ("quad_vel", readout.vel[0]), ("quad_quat", readout.quat[0]),
                         ("quad_omega", readout.omega[0]), ("thrust", readout.thrust[0])):
            np.testing.assert_array_equal(got, st[key], err_msg=key)
        y, x = readout.yaw_args[0].T
        np.testing.assert_array_equal(np.arctan2(y, x), st["yaw"])
        assert tuple(readout.contacts[0]) == env.sim.contacts()
        if terminated or truncated:
            break
    assert info["termination"] == "crash:quad_ground" and readout.contacts[0, 0]
