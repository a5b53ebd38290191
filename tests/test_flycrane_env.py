"""FlyCrane-v1: API checkers, determinism, reward terms, and the statics of its cables.

Covers: the Gymnasium and stable-baselines3 env checkers at the ``velocity``,
``acceleration`` and ``thrust_vector`` levels; seeded determinism (same seed and actions
give the same physical state bit for bit, other seeds differ); reward == sum of the
``reward_*`` terms; the info keys of eq. (11) and conditions (12)-(14); in a static
hover the six simulated tensions equal ``CableSystemModel.static_tensions`` of the
rigid-body load (d = 6); and along the nominal quintic from home to the paper's target
the static tensions stay positive (the cables stay taut, as the scenario file says).
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import multilift  # noqa: F401  (registers the ids)
from multilift.controllers.registry import get_controller_spec
from multilift.envs.models.flycrane import FlyCraneModel, rotation_from_euler
from multilift.envs.models.rotations import quats_to_rots
from multilift.evaluation.policies import ControllerPolicy

pytestmark = pytest.mark.integration

ENV_ID = "multilift/FlyCrane-v1"
LEVELS = ["velocity", "acceleration", "thrust_vector"]


def make(**kwargs):
    kwargs.setdefault("compute_capacity_margin", False)
    kwargs.setdefault("compute_hinf", True)
    return gym.make(ENV_ID, **kwargs)


def hover_action(env) -> np.ndarray:
    """Normalised action holding the present configuration still."""
    u = env.unwrapped
    if u.action_level in ("acceleration", "velocity"):
        return np.zeros(u.action_space.shape)  # the onboard loop holds the vehicles
    state = u.physical_state()
    rot = quats_to_rots(state["load_quat"])
    dirs = u.truth.cable_directions(state["quad_pos"], state["load_pos"], rot)
    thrust = u.truth.thrust_vectors(u.truth.static_tensions(dirs, rot), dirs)
    return u.action_map.to_normalized(thrust)


def robust_policy(env) -> ControllerPolicy:
    """The robust kinematic controller on the env's nominal model."""
    u = env.unwrapped
    spec = get_controller_spec("robust-kinematic")
    policy = ControllerPolicy(spec.build(u.nominal_config(), None), env)
    policy.reset()
    return policy


@pytest.mark.parametrize("level", LEVELS)
def test_env_checkers_pass(level: str) -> None:
    env = make(action_level=level)
    with warnings.catch_warnings():
        # Unbounded Box observations are deliberate (as Gymnasium's MuJoCo envs).
        warnings.filterwarnings("ignore", message=".*Box observation space (min|max)imum")
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)
    env.close()


@pytest.mark.parametrize("level", LEVELS)
def test_reward_is_sum_of_terms_and_info_keys(level: str) -> None:
    env = make(action_level=level, scenario="flycrane/nominal")
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    assert obs.shape == (57,)
    rng = np.random.default_rng(0)
    base = hover_action(env)
    for _ in range(20):
        action = np.clip(base + rng.uniform(-0.1, 0.1, base.shape), -1, 1).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        assert env.observation_space.contains(obs)
        terms = {k: v for k, v in info.items() if k.startswith("reward_")}
        assert set(terms) == {"reward_alive", "reward_position", "reward_position_coarse",
                              "reward_angle", "reward_angle_coarse", "reward_effort"}
        assert reward == pytest.approx(sum(terms.values()), abs=1e-12)
        assert not (terminated or truncated)
    # Eq. (11) and the terms of conditions (12)-(14) (no model error: dJ = 0).
    for key in ("eq_norm", "w_norm", "iota2_now", "rho2_now"):
        assert np.isfinite(info[key]) and info[key] >= 0, key
    if info["w_norm"] > 1e-9:
        assert info["hinf_ratio"] == pytest.approx(info["eq_norm"] / info["w_norm"])
    else:  # w = 0 at hover below the velocity level (d is not measured there)
        assert info["hinf_ratio"] in (0.0, np.inf)
    assert info["delta2_now"] == 0.0
    assert info["iota2_now"] > 0.05  # sigma_min(J)^2 near home (0.53^2 = 0.28 at home)
    assert info["v_r"].shape == (3, 3)
    assert np.array_equal(info["v_r"], env.unwrapped.physical_state()["quad_vel"])
    if level == "velocity":
        assert np.allclose(info["v_ref"], env.unwrapped.action_map.to_physical(action))
    else:
        assert "v_ref" not in info
    env.close()


def rollout(env, seed: int, steps: int = 40) -> list[dict]:
    """Physical states under a fixed (seeded) action sequence."""
    env.reset(seed=seed)
    rng = np.random.default_rng(1234)
    base = hover_action(env)
    states = [env.unwrapped.physical_state()]
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(
            np.clip(base + rng.uniform(-0.1, 0.1, base.shape), -1, 1)
        )
        states.append(env.unwrapped.physical_state())
        assert not (terminated or truncated)
    return states


def same_trajectory(a: list[dict], b: list[dict]) -> bool:
    return len(a) == len(b) and all(
        sa.keys() == sb.keys() and all(np.array_equal(sa[k], sb[k]) for k in sa)
        for sa, sb in zip(a, b, strict=True)
    )


@pytest.mark.parametrize("level", ["velocity", "thrust_vector"])
def test_seeded_determinism(level: str) -> None:
    # Hover starts within +-2 cm, +-2 deg of home, drawn from the env's generator.
    env_a, env_b = make(action_level=level), make(action_level=level)
    states_a = rollout(env_a, seed=7)
    assert same_trajectory(states_a, rollout(env_b, seed=7))
    assert same_trajectory(states_a, rollout(env_a, seed=7))  # reset again, same episode
    states_c = rollout(env_b, seed=8)
    assert not np.array_equal(states_a[0]["load_pos"], states_c[0]["load_pos"])
    assert not same_trajectory(states_a, states_c)


def test_seeded_determinism_of_a_closed_loop_run() -> None:
    # flycrane/nominal starts exactly at home; seeds differ only in the measurement
    # noise, which the controller feeds back into the physics.
    def fly(seed: int) -> list[dict]:
        env = make(scenario="flycrane/nominal")
        policy = robust_policy(env)
        obs, _ = env.reset(seed=seed)
        states = []
        for _ in range(60):
            obs, *_ = env.step(policy.predict(obs, deterministic=True)[0])
            states.append(env.unwrapped.physical_state())
        return states

    first = fly(3)
    assert same_trajectory(first, fly(3))
    other = fly(4)
    assert np.array_equal(first[0]["time"], other[0]["time"])
    assert not same_trajectory(first, other)


@pytest.mark.parametrize("fidelity", ["rigid_body", "ideal_thrust"])
def test_hover_tensions_match_static_tensions(fidelity: str) -> None:
    # Fly the robust controller for 3 s at flycrane/hover, then compare the six
    # simulated tensions with t = W^-1 (-m_L g) of the rigid-body load (d = 6, m = 6).
    env = make(scenario="flycrane/hover", fidelity=fidelity)
    u = env.unwrapped
    assert u.truth.d == 6 and u.truth.m == 6
    policy = robust_policy(env)
    obs, _ = env.reset(seed=3)
    worst = 0.0
    for k in range(300):
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs, deterministic=True)[0])
        assert not (terminated or truncated)
        if k >= 250:  # the last 0.5 s
            state = u.physical_state()
            rot = quats_to_rots(state["load_quat"])
            dirs = u.truth.cable_directions(state["quad_pos"], state["load_pos"], rot)
            static = u.truth.static_tensions(dirs, rot)
            assert np.all(static > 0.5)  # about 0.67 N each near home
            worst = max(worst, float(np.max(np.abs(state["cable_tension"] / static - 1.0))))
    assert worst < 0.02, f"simulated tensions differ from the statics by {worst:.2%}"
    env.close()


def test_static_tensions_stay_positive_along_the_nominal_quintic() -> None:
    # The paper's experiments 1-3 move from home to p_L = (0.28, -0.06, 0.7) m,
    # eta_L = (8, 13, 53) deg, alpha = (32, 20, 62) deg in 20 s: at every point of the
    # planned quintic the rigid-body statics need positive tensions in all six cables,
    # with the quasi-static load acceleration of the quintic too.
    env = make(scenario="flycrane/nominal")
    u = env.unwrapped
    model = FlyCraneModel.from_config(u.config)
    task = u.scenario.task
    assert np.allclose(u.trajectory(0.0).pos, u.home)
    goal = u.trajectory(task.duration_s).pos
    assert np.allclose(goal[:3], [0.28, -0.06, 0.7])
    assert np.allclose(np.rad2deg(goal[3:]), [8, 13, 53, 32, 20, 62])
    lowest = np.inf
    for t in np.linspace(0.0, task.duration_s, 261):
        ref = u.trajectory(float(t))
        rot = rotation_from_euler(ref.pos[3:6])
        quad_pos = model.forward_kinematics(ref.pos)
        dirs = u.truth.cable_directions(quad_pos, ref.pos[:3], rot)
        for acc in (None, ref.acc[:3]):
            tensions = u.truth.static_tensions(dirs, rot, load_acc=acc)
            lowest = min(lowest, float(np.min(tensions)))
    assert lowest > 0.1, f"a cable would go slack (lowest static tension {lowest:.3f} N)"
    env.close()
