"""FPR-v1: API checkers, determinism, the tree's state readout, and the shared core on it.

Covers: Gymnasium's and stable-baselines3's checkers at every action level and both
fidelities; seeded determinism; ``physical_state()`` (``leg_angle`` added) against
MuJoCo's own named accessors of the same MjData; the compiled step on ball-mounted
quadrotors against a period run with plain ``mujoco.mj_step`` (bit for bit); the trim
(a zero action holds the home configuration); the external wrench with the tool's
contact (against ``np.cross``); arguments the FPR refuses, by name.
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import multilift  # noqa: F401  (registers the ids)
from multilift.envs.flight import control

pytestmark = pytest.mark.integration

ENV_ID = "multilift/FPR-v1"
COMBOS = [("rigid_body", level) for level in control.LEVELS] + [
    ("ideal_thrust", level) for level in control.LEVELS[:3]]


@pytest.mark.parametrize(("fidelity", "level"), COMBOS)
def test_env_checkers_pass_and_zero_action_holds(fidelity: str, level: str) -> None:
    env = gym.make(ENV_ID, fidelity=fidelity, action_level=level)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*Box observation space (min|max)imum")
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)
    scen = {"base": "hover", "task": {"initial_noise": [0.0] * 9}}
    env = gym.make(ENV_ID, fidelity=fidelity, action_level=level, scenario=scen)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert info["position_error_m"] < 1e-9 and info["angle_error_rad"] < 1e-9
    for _ in range(100):  # 1 s of the trim: the home configuration holds
        obs, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
        assert not terminated
        assert reward == pytest.approx(sum(v for k, v in info.items() if k.startswith("reward_")))
    assert info["position_error_m"] < 0.01 and info["angle_error_rad"] < np.deg2rad(1.0)
    env.close()


def test_same_seed_same_episode_and_other_seeds_differ() -> None:
    scen = {"base": "hover", "measurement": {"position_noise_m": 0.001, "angle_noise_deg": 0.5}}

    def run(seed: int) -> np.ndarray:
        env = gym.make(ENV_ID, scenario=scen)
        obs, _ = env.reset(seed=seed)
        out = [obs]
        rng = np.random.default_rng(5)
        for _ in range(30):
            out.append(env.step(0.2 * rng.uniform(-1, 1, 9))[0])
        return np.array(out)

    np.testing.assert_array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


@pytest.mark.parametrize("fidelity", ["rigid_body", "ideal_thrust"])
def test_physical_state_matches_mujoco_accessors(fidelity: str) -> None:
    env = gym.make(ENV_ID, fidelity=fidelity)
    env.reset(seed=2)
    rng = np.random.default_rng(0)
    for _ in range(25):
        env.step(0.3 * rng.uniform(-1, 1, 9))
    u = env.unwrapped
    state = u.physical_state()
    m, d = u.model, u.data
    assert set(state) >= {"time", "quad_pos", "quad_vel", "quad_quat", "quad_omega", "thrust",
                          "load_pos", "load_vel", "load_quat", "load_omega", "leg_angle"}
    probe = mujoco.MjData(m)
    mujoco.mj_copyData(probe, m, d)
    mujoco.mj_forward(m, probe)
    vel6 = np.zeros(6)
    for i in range(3):
        body = m.body(f"quad{i}").id
        np.testing.assert_allclose(state["quad_pos"][i], probe.xpos[body], atol=1e-12)
        mujoco.mj_objectVelocity(m, probe, mujoco.mjtObj.mjOBJ_BODY, body, vel6, 0)
        np.testing.assert_allclose(state["quad_vel"][i], vel6[3:], atol=1e-10)
        if fidelity == "rigid_body":
            np.testing.assert_allclose(state["quad_quat"][i], probe.xquat[body], atol=1e-12)
            mujoco.mj_objectVelocity(m, probe, mujoco.mjtObj.mjOBJ_BODY, body, vel6, 1)
            np.testing.assert_allclose(state["quad_omega"][i], vel6[:3], atol=1e-10)
    hinges = [m.joint(f"leg{i}/hinge").qposadr[0] for i in range(3)]
    np.testing.assert_array_equal(state["leg_angle"], d.qpos[hinges])
    x = u.true_coordinates()
    np.testing.assert_allclose(x[6:], state["leg_angle"], atol=1e-9)  # from positions
    np.testing.assert_allclose(state["load_pos"], probe.xpos[m.body("platform").id], atol=1e-12)


@pytest.mark.parametrize(("fidelity", "level"), [("rigid_body", "thrust_vector"),
                                                 ("rigid_body", "velocity"),
                                                 ("ideal_thrust", "acceleration")])
def test_compiled_step_equals_plain_mj_step(fidelity: str, level: str) -> None:
    """One period through the kernel equals the onboard loop + ``mujoco.mj_step`` in Python."""
    env = gym.make(ENV_ID, action_level=level, fidelity=fidelity)
    env.reset(seed=1)
    u = env.unwrapped
    sim, kern = u.sim, u._kernel
    rng = np.random.default_rng(3)
    for _ in range(3):
        env.step(0.3 * rng.uniform(-1, 1, 9))
    d = mujoco.MjData(u.model)
    mujoco.mj_copyData(d, u.model, u.data)
    observer, saturated = kern.observer[0].copy(), np.zeros(3, dtype=np.bool_)
    action = 0.3 * rng.uniform(-1, 1, 9)
    env.step(action)
    command = kern.command[0].copy()
    fd, rot = np.empty(3), np.empty((3, 3))
    for _ in range(sim.n_substeps):
        mujoco.mj_forward(u.model, d)  # the sensors of the present state
        for i in range(3):
            control.onboard_step(i, sim._level_code, fidelity == "rigid_body", command,
                                 kern.bias[0].copy(),
                                 sim._params, sim._mixer_inv, sim.layout.adr, d.qpos, d.qvel,
                                 d.ctrl, observer, u.model.opt.timestep,
                                 u.config.physics.gravity, saturated, fd, rot, d.sensordata,
                                 sim.layout.quad_sensors)
        mujoco.mj_step(u.model, d)
    np.testing.assert_array_equal(d.qpos, u.data.qpos)
    np.testing.assert_array_equal(d.qvel, u.data.qvel)
    np.testing.assert_array_equal(observer, kern.observer[0])


def test_refused_arguments_are_named() -> None:
    with pytest.raises(ValueError, match="cable_length"):
        gym.make(ENV_ID, cable_length=1.0)
    with pytest.raises(ValueError, match="compute_capacity_margin"):
        gym.make(ENV_ID, compute_capacity_margin=True)
    with pytest.raises(ValueError, match="leg"):
        gym.make(ENV_ID, config={"leg": {"lenght": 0.5}})
    with pytest.raises(ValueError, match="scenario"):
        gym.make(ENV_ID, scenario="fpr/hovr")
    with pytest.raises(ValueError, match="surface.height"):
        gym.make(ENV_ID, config={"surface": {"enabled": True, "height": 0.95}})


def test_payload_mass_sets_the_platform_and_trim_thrusts_hold_eq_9() -> None:
    env = gym.make(ENV_ID, payload_mass=0.5)
    u = env.unwrapped
    assert u.config.platform.mass == 0.5
    assert u.model.body_mass[u.model.body("platform").id] == 0.5
    thrust = u.action_map.trim
    total = 0.5 + 3 * (u.config.leg.mass + u.config.quadrotor.mass)
    # Vertically the trim thrusts carry the whole robot.
    assert thrust[:, 2].sum() == pytest.approx(total * u.config.physics.gravity, rel=1e-9)


def test_render_rgb_array() -> None:
    env = gym.make(ENV_ID, render_mode="rgb_array", render_size=(48, 64))
    env.reset(seed=0)
    try:
        frame = env.render()
    except Exception as err:  # no OpenGL backend on this machine
        pytest.skip(f"no headless OpenGL: {err}")
    assert frame.shape == (48, 64, 3) and frame.std() > 0


def test_vector_entry_point_copies_equal_single_envs() -> None:
    venv = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=0)
    rng = np.random.default_rng(1)
    actions = 0.2 * rng.uniform(-1, 1, (10, 3, 9)).astype(np.float32)
    for a in actions:
        obs, *_ = venv.step(a)
    single = gym.make(ENV_ID)
    o, _ = single.reset(seed=2)  # copy e is seeded seed + e
    for a in actions:
        o, *_ = single.step(a[2])
    np.testing.assert_array_equal(obs[2], o)


def test_configs_that_start_in_contact_are_refused() -> None:
    from multilift.configs.fpr_schema import load_fpr_config

    with pytest.raises(ValueError, match="quadrotors 0 and 1"):
        load_fpr_config({"leg": {"length": 0.2, "home_angle_deg": 80.0}})
    with pytest.raises(ValueError, match="tool tip"):
        load_fpr_config({"home_position": [0.0, 0.0, 0.2]})
    cfg = load_fpr_config({"leg": {"length": 0.8}})
    assert cfg.leg.length == 0.8 and cfg.platform.mass == 0.30


def test_external_wrench_adds_the_tool_contact_at_the_tip() -> None:
    """The wrench in ``info`` is xfrc_applied plus (0, 0, f) at the tip, bit for bit."""
    env = gym.make(ENV_ID, scenario="fpr/contact", config={"surface": {"enabled": True}})
    env.reset(seed=1)
    sim = env.unwrapped.sim
    d, body, rng = sim.data, sim._load_body, np.random.default_rng(0)
    for _ in range(50):  # contact states written into the MjData (no stepping)
        d.xpos[body], d.site_xpos[sim._tip_site] = rng.normal(size=3), rng.normal(size=3)
        d.xfrc_applied[body] = rng.normal(size=6)
        force = float(abs(rng.normal()))
        d.sensordata[sim._tool_force_adr] = force
        expected = d.xfrc_applied[body].copy()
        expected[2] += force
        expected[3:] += np.cross(d.site_xpos[sim._tip_site] - d.xpos[body], (0.0, 0.0, force))
        assert sim.tool_force() == force
        assert sim.external_wrench().tobytes() == expected.tobytes()
        assert sim.external_wrench(force).tobytes() == expected.tobytes()
