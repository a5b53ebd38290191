"""Pinned trajectory hashes: each id's seeded rollout, so a change in behaviour is seen.

An id's observations, rewards and ``info`` numerics over a short seeded rollout are
hashed (values written to 10 significant digits, so that a last-bit difference of
another CPU rarely matters) and compared with the value pinned here, one per (id,
action level, fidelity), plus the batched vector env and the multi-agent local views.
Each id's spaces are pinned too. A failure means the env's dynamics, spaces or reward
changed: that needs the id's version bumped (``-v1`` -> ``-v2``) and a changelog line
saying why, then the new hash pinned here. A deliberate refactor must leave every hash as it is.
"""

import hashlib

import gymnasium as gym
import numpy as np
import pytest

import multilift  # noqa: F401 - registers the ids
from multilift.envs import parallel_env, parallel_vec_env

pytestmark = pytest.mark.integration

STEPS = 12
#: Seeded measurement noise, mocap rate and latency: the noise path is pinned too.
NOISY = {"measurement": {"rate_hz": 150, "latency_s": 0.005, "position_noise_m": 0.001,
                         "angle_noise_deg": 1.0, "velocity_noise_m_s": 0.01}}
#: (id, action level, fidelity) -> pinned hash.
PINNED = {
    ("ACTS-v1", "thrust_vector", "rigid_body"): "c325a44b0266bf3c",
    ("ACTS-v1", "thrust_vector", "ideal_thrust"): "4c4e744eaba3e8ff",
    ("ACTS-v1", "thrust_vector", "analytic"): "3b91b7f02a679bcb",
    ("ACTS-v1", "velocity", "rigid_body"): "fa373fa2cca1df7f",
    ("ACTS-v1", "velocity", "ideal_thrust"): "b5ad27b602007be6",
    ("ACTS-v1", "velocity", "analytic"): "b7ec0b25970cfbfc",
    ("FlyCrane-v1", "velocity", "rigid_body"): "17187c2dad518212",
    ("FlyCrane-v1", "velocity", "ideal_thrust"): "48bcebc869a7b78c",
    ("FlyCrane-v1", "acceleration", "rigid_body"): "a89b868eb52241e2",
    ("FlyCrane-v1", "acceleration", "ideal_thrust"): "f4e3d55ce22b83fa",
    ("FPR-v1", "thrust_vector", "rigid_body"): "e93ebf72b5b0630e",
    ("FPR-v1", "rotor", "rigid_body"): "fdf9735dbabefc11",
    ("FPR-v1", "acceleration", "ideal_thrust"): "b860a42b89b8cdab",
}
#: Batched and multi-agent rollouts -> pinned hash.
PINNED_VIEWS = {
    "vector:ACTS-v1:integral+margin": "662eafebf2cee9ab",
    "parallel:ACTS": "59ca03a1f9cf0a2b",
    "parallel:ACTS:communication": "5d878b0dae0d42c9",
    "parallel:FlyCrane:ideal_thrust": "2044e60d5f8a179d",
    "parallel:FPR": "02bf64d058fa97bc",
    "parallel_vec:FlyCrane": "9192d9890c63ede2",
    "single:BearingFormation-v0": "7b26fa439e7d384a",
    "vector:BearingFormation-v0": "764fee488b66daa6",
}
#: Info keys whose numbers are hashed (where the env has them).
INFO_KEYS = ("time", "cable_tension", "thrust", "saturated", "position_error_m",
             "angle_error_rad", "reward_alive", "reward_position", "reward_position_coarse",
             "reward_angle", "reward_effort", "capacity_margin", "reward_capacity_margin",
             "leg_angle", "tool_force", "external_wrench")


def _scenario(env_id, fidelity):
    system = {"ACTS": "acts", "FlyCrane": "flycrane", "FPR": "fpr"}[env_id.split("-")[0]]
    scen = {"base": "hover", "name": f"{system}/pinned", "task": {"duration_s": 1.0}}
    if fidelity == "rigid_body":
        scen.update(NOISY)
    return scen


def _digest(parts):
    """sha256 of the numbers of ``parts`` written to 10 significant digits."""
    values = np.concatenate([np.asarray(p, dtype=np.float64).ravel() for p in parts])
    text = ",".join(f"{v:.9e}" for v in values.tolist())
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _actions(rng, size, amplitude=0.3):
    return (amplitude * rng.uniform(-1.0, 1.0, size)).astype(np.float32)


def single_rollout(env_id, level, fidelity):
    """The numbers of a seeded rollout of one env (observations, rewards, info)."""
    env = gym.make(f"multilift/{env_id}", action_level=level, fidelity=fidelity,
                   scenario=_scenario(env_id, fidelity))
    rng = np.random.default_rng(7)
    obs, info = env.reset(seed=11)
    parts = [obs]
    for _ in range(STEPS):
        obs, reward, terminated, truncated, info = env.step(_actions(rng, env.action_space.shape))
        parts += [obs, [reward, terminated, truncated]]
        parts += [np.asarray(info[key], dtype=np.float64) for key in INFO_KEYS if key in info]
        if terminated or truncated:
            break
    env.close()
    return parts


def vector_rollout():
    """Three batched ACTS copies with the integral and capacity-margin observations."""
    envs = gym.make_vec("multilift/ACTS-v1", num_envs=3, vectorization_mode="vector_entry_point",
                        integral_time_constant_s=0.5, compute_capacity_margin=True,
                        observe_capacity_margin=True, scenario=_scenario("ACTS", "rigid_body"))
    rng = np.random.default_rng(5)
    obs, _ = envs.reset(seed=3)
    parts = [obs]
    for _ in range(STEPS):
        obs, reward, terminated, truncated, info = envs.step(
            _actions(rng, envs.action_space.shape))
        parts += [obs, reward, terminated, truncated, info["capacity_margin"]]
    envs.close()
    return parts


def parallel_rollout(name, communication=None, fidelity="rigid_body"):
    """A PettingZoo env's local observations and rewards over a seeded rollout."""
    env = parallel_env(name, communication=communication, fidelity=fidelity,
                       integral_time_constant_s=0.5)
    rng = np.random.default_rng(9)
    obs, _ = env.reset(seed=4)
    parts = [obs[a] for a in env.possible_agents] + [env.state()]
    for _ in range(STEPS):
        actions = {a: _actions(rng, env.action_space(a).shape) for a in env.agents}
        obs, rewards, _, _, _ = env.step(actions)
        parts += [obs[a] for a in env.agents] + [[rewards[a] for a in env.agents]]
    env.close()
    return parts


def parallel_vec_rollout(name):
    """Two batched teams' local observations, rewards and global states."""
    env = parallel_vec_env(name, 2)
    rng = np.random.default_rng(2)
    obs, _ = env.reset(seed=6)
    parts = [obs, env.state()]
    for _ in range(STEPS):
        obs, rewards, _, _, _ = env.step(_actions(rng, (2, env.n_agents, env.act_dim)))
        parts += [obs, rewards, env.state()]
    env.close()
    return parts


#: Sensing noise, camera cones, an obstacle and a manoeuvre from 0.2 s.
FORMATION = {"base": "formation/obstacle", "task": {"duration_s": 1.0, "manoeuvre": {
    "start_time_s": 0.2, "velocity": [0.4, 0.0, 0.1], "yaw_rate_deg_s": 10.0,
    "scale_rate": 0.01}}}
FORMATION_INFO = ("time", "bearing_error", "manoeuvre_error", "out_of_view", "visible",
                  "min_distance_m", "min_obstacle_clearance_m", "command", "thrust",
                  "saturated", "reward_alive", "reward_bearing", "reward_manoeuvre",
                  "reward_effort")


def formation_rollout(num_envs=None):
    """The bearing formation's single env, or its batch of ``num_envs`` copies."""
    if num_envs is None:
        env = gym.make("multilift/BearingFormation-v0", scenario=FORMATION)
    else:
        env = gym.make_vec("multilift/BearingFormation-v0", num_envs=num_envs,
                           vectorization_mode="vector_entry_point", scenario=FORMATION)
    rng = np.random.default_rng(8)
    obs, _ = env.reset(seed=12)
    parts = [obs]
    for _ in range(STEPS):
        obs, reward, terminated, truncated, info = env.step(_actions(rng, env.action_space.shape,
                                                                     amplitude=1.0))
        parts += [obs, np.ravel(reward), np.ravel(terminated), np.ravel(truncated)]
        parts += [np.asarray(info[key], dtype=np.float64) for key in FORMATION_INFO]
    env.close()
    return parts


VIEWS = {
    "vector:ACTS-v1:integral+margin": vector_rollout,
    "parallel:ACTS": lambda: parallel_rollout("ACTS"),
    "parallel:ACTS:communication": lambda: parallel_rollout(
        "ACTS", {"neighbours": True, "delay_steps": 1, "drop_rate": 0.0}),
    "parallel:FlyCrane:ideal_thrust": lambda: parallel_rollout("FlyCrane",
                                                               fidelity="ideal_thrust"),
    "parallel:FPR": lambda: parallel_rollout("FPR"),
    "parallel_vec:FlyCrane": lambda: parallel_vec_rollout("FlyCrane"),
    "single:BearingFormation-v0": formation_rollout,
    "vector:BearingFormation-v0": lambda: formation_rollout(3),
}

_BUMP = ("changed: the env's behaviour differs from the pinned one. If that is intended, "
         "bump the id's version (-v1 -> -v2), add a changelog line saying why, and pin the "
         "new hash {new!r} here; a refactor must not change it")
#: Each id's spaces (shapes, dtypes, bounds) at its defaults -> pinned hash: a space
#: change is a version bump too, though no trajectory may show it.
PINNED_SPACES = {
    "ACTS-v1": "016a53332929a7ac",
    "FlyCrane-v1": "016a53332929a7ac",
    "CableTeam-v1": "dc951472f461162f",
    "FPR-v1": "016a53332929a7ac",
    "BearingFormation-v0": "ba80712f7c5d36fc",
}


def spaces_of(env_id):
    """The numbers of an id's observation and action spaces at its defaults."""
    env = gym.make(f"multilift/{env_id}")
    parts = []
    for space in (env.observation_space, env.action_space):
        parts += [space.shape, [np.dtype(space.dtype).itemsize], space.low, space.high]
    env.close()
    return parts


@pytest.mark.parametrize("key", sorted(PINNED), ids="/".join)
def test_trajectory_hash(key):
    new = _digest(single_rollout(*key))
    assert new == PINNED[key], f"{'/'.join(key)} " + _BUMP.format(new=new)


@pytest.mark.parametrize("env_id", sorted(PINNED_SPACES))
def test_spaces_hash(env_id):
    new = _digest(spaces_of(env_id))
    assert new == PINNED_SPACES[env_id], f"{env_id}'s spaces " + _BUMP.format(new=new)


@pytest.mark.parametrize("key", sorted(PINNED_VIEWS))
def test_view_hash(key):
    new = _digest(VIEWS[key]())
    assert new == PINNED_VIEWS[key], f"{key} " + _BUMP.format(new=new)
