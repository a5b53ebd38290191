"""The compiled step's outputs against an independent numpy reading of the same state."""


import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest

import multilift  # noqa: F401
from multilift.envs.models.rotations import quats_to_rots, wrap_angles

NOISY = {"base": "hover", "measurement": {"position_noise_m": 0.01, "angle_noise_deg": 2.0,
                                          "velocity_noise_m_s": 0.05}}
CASES = [
    ("multilift/ACTS-v1", "rigid_body", "acts/trig-200hz"),
    ("multilift/ACTS-v1", "ideal_thrust", NOISY),
    ("multilift/FlyCrane-v1", "rigid_body", NOISY),
    ("multilift/FlyCrane-v1", "ideal_thrust", "flycrane/hover"),
]


def expected_observation(u) -> np.ndarray:
    """The documented observation layout, from the public accessors, in numpy."""
    meas, ref = u.measurement(), u.reference()
    q, q_dot = u.coordinates(meas)
    parts = [wrap_angles(ref.pos - q, u.angle_mask), ref.vel - q_dot, ref.acc,
             (meas["quad_pos"] - meas["load_pos"]).ravel(), meas["quad_vel"].ravel(),
             meas["load_vel"]]
    if u.fidelity == "rigid_body":
        parts.append(quats_to_rots(meas["quad_quat"])[:, :, 2].ravel())
    scale, low, high = u.observation_scaling()
    return np.clip(np.concatenate(parts) * scale, low, high).astype(np.float32)


@pytest.mark.parametrize(("env_id", "fidelity", "scenario"), CASES)
def test_step_outputs_match_numpy(env_id, fidelity, scenario):
    env = gym.make(env_id, fidelity=fidelity, scenario=scenario)
    u = env.unwrapped
    obs, info = env.reset(seed=3)
    np.testing.assert_allclose(obs, expected_observation(u), rtol=1e-5, atol=1e-6)
    rng = np.random.default_rng(0)
    hover = u.action_map.to_normalized(
        u._static_thrusts(*u._positions_from_coordinates(u.home, u.config))
    ) if u.action_level == "thrust_vector" else np.zeros(u.action_space.shape)
    for _ in range(20):
        action = np.clip(hover + 0.05 * rng.standard_normal(hover.shape), -1, 1).astype(
            np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        assert not terminated
        np.testing.assert_allclose(obs, expected_observation(u), rtol=1e-5, atol=1e-6)
        state, ref = u.physical_state(), u.reference()
        np.testing.assert_allclose(info["cable_tension"], state["cable_tension"])
        np.testing.assert_allclose(info["thrust"], state["thrust"])
        q_true, _ = u.coordinates(state)
        np.testing.assert_allclose(u.true_coordinates(), q_true, atol=1e-12)
        err = wrap_angles(ref.pos - q_true, u.angle_mask)
        assert info["position_error_m"] == pytest.approx(np.linalg.norm(err[:3]), abs=1e-12)
        assert info["angle_error_rad"] == pytest.approx(np.linalg.norm(err[u.angle_mask]),
                                                        abs=1e-12)
        mean_sq = np.sum(action.astype(float)**2) / u.truth.n
        effort = u.reward_weights["effort"] * np.exp(-mean_sq / u.reward_widths["effort"])
        assert info["reward_effort"] == pytest.approx(effort, rel=1e-9)
        position = u.reward_weights["position"] * np.exp(
            -(np.linalg.norm(err[:3]) / u.reward_widths["position_m"]) ** 2)
        assert info["reward_position"] == pytest.approx(position, rel=1e-9)
        assert 0.0 < reward <= 1.0
        assert reward == pytest.approx(sum(v for k, v in info.items() if k.startswith("reward_")))
        assert ref.time == pytest.approx(info["time"]) and info["time"] == u.data.time


def test_measurement_noise_stays_within_its_bounds():
    env = gym.make("multilift/ACTS-v1", scenario=NOISY)
    u = env.unwrapped
    env.reset(seed=5)
    pos_dev, vel_dev, angle_dev = [], [], []
    for _ in range(50):
        env.step(np.zeros(9, dtype=np.float32) + np.float32(0.1))
        meas, state = u.measurement(), u.sim.measured_state()  # noisy, noise-free
        pos_dev.append(np.abs(meas["quad_pos"] - state["quad_pos"]).max())
        vel_dev.append(np.abs(meas["load_vel"] - state["load_vel"]).max())
        rel = quats_to_rots(state["quad_quat"]).transpose(0, 2, 1) @ quats_to_rots(
            meas["quad_quat"])
        angle_dev.append(np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1))
                         .max())
    # Bounded by the half-widths, and not degenerate (the noise is there).
    assert 0.005 < max(pos_dev) <= 0.01 + 1e-12
    assert 0.025 < max(vel_dev) <= 0.05 + 1e-12
    assert np.deg2rad(1.0) < max(angle_dev) <= np.deg2rad(2.0) + 1e-9


def test_same_seed_same_noisy_episode():
    runs = []
    for _ in range(2):
        env = gym.make("multilift/ACTS-v1", scenario=NOISY)
        obs = [env.reset(seed=9)[0]]
        obs += [env.step(np.full(9, 0.1, dtype=np.float32))[0] for _ in range(10)]
        runs.append(np.stack(obs))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_numerical_divergence_terminates_single_and_batched(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its instability warning to MUJOCO_LOG.TXT
    env = gym.make("multilift/ACTS-v1")
    env.reset(seed=0)
    env.unwrapped.data.qvel[:] = np.nan  # MuJoCo resets the data; its clock restarts
    _, reward, terminated, truncated, info = env.step(np.zeros(9, dtype=np.float32))
    assert terminated and not truncated and info["reward_alive"] == 0.0
    venv = gym.make_vec("multilift/ACTS-v1", num_envs=3, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    venv.unwrapped.envs[1].sim.data.qvel[:] = np.nan
    _, rewards, terminated, truncated, info = venv.step(np.zeros((3, 9), dtype=np.float32))
    assert terminated.tolist() == [False, True, False] and not truncated.any()
    alive = venv.unwrapped.envs[0].reward_weights["alive"]
    assert info["reward_alive"].tolist() == [alive, 0.0, alive]
    assert info["termination"][1] == "diverged"


@pytest.mark.parametrize("fidelity", ["rigid_body", "ideal_thrust"])
def test_crash_sensors_match_mujoco_contacts(fidelity):
    """info["contacts"] (the scene's contact sensors) equals a classification of MjData's
    contact list, step by step through a fall onto the floor."""
    env = gym.make("multilift/ACTS-v1", fidelity=fidelity)
    u = env.unwrapped
    env.reset(seed=1)
    m, d = u.model, u.data
    quads = {m.geom(f"quad{i}/hull").id for i in range(u.truth.n)}
    floor, load = m.geom("floor").id, m.geom("load/hull").id
    seen = False
    for _ in range(300):
        *_, terminated, _, info = env.step(-np.ones(9, dtype=np.float32))  # no thrust
        pairs = [set(g) for g in d.contact.geom[: d.ncon]]
        expected = (any(p <= quads and len(p) == 2 for p in pairs),
                    any(floor in p and p & quads for p in pairs),
                    any(p == {floor, load} for p in pairs))
        flags = (info["contact_quad_quad"], info["contact_quad_ground"],
                 info["contact_load_ground"])
        c = u.contact_events()
        assert flags == (c.quad_quad, c.quad_ground, c.load_ground) == expected
        seen = seen or any(expected)
        if terminated:
            break
    assert seen and terminated


@pytest.mark.parametrize("copy_env", [copy.deepcopy, lambda e: pickle.loads(pickle.dumps(e))])
def test_copied_env_steps_its_own_simulation(copy_env):
    """A copy rebuilds its kernel over its own MjData: stepping it leaves the original alone,
    and both then follow the same trajectory."""
    env = gym.make("multilift/ACTS-v1", scenario=NOISY).unwrapped
    env.reset(seed=4)
    for _ in range(5):
        env.step(np.full(9, 0.1, dtype=np.float32))
    twin = copy_env(env)
    np.testing.assert_array_equal(twin.measurement()["load_pos"], env.measurement()["load_pos"])
    before = env.data.qpos.copy()
    twin_obs = [twin.step(np.full(9, 0.1, dtype=np.float32))[0] for _ in range(5)]
    np.testing.assert_array_equal(env.data.qpos, before)
    env_obs = [env.step(np.full(9, 0.1, dtype=np.float32))[0] for _ in range(5)]
    np.testing.assert_array_equal(np.stack(twin_obs), np.stack(env_obs))
    with pytest.raises(TypeError, match="raw addresses"):
        copy.deepcopy(env._kernel)
