"""The env core's pieces: every backend is a Physics, the task holds layout, reward, limits."""

import gymnasium as gym
import numpy as np
import pytest

import multilift  # noqa: F401  (registers the ids)
from multilift.envs.core.physics import MujocoPhysics, Physics
from multilift.envs.core.team_task import TeamTask


@pytest.mark.parametrize(("env_id", "fidelity", "mujoco"), [
    ("multilift/ACTS-v1", "rigid_body", True), ("multilift/ACTS-v1", "analytic", False),
    ("multilift/FPR-v1", "rigid_body", True)])
def test_every_backend_is_a_physics(env_id, fidelity, mujoco):
    env = gym.make(env_id, fidelity=fidelity)
    u = env.unwrapped
    assert isinstance(u.sim, Physics)
    assert isinstance(u.sim, MujocoPhysics) == mujoco
    env.close()


def test_the_task_owns_layout_reward_and_limits():
    env = gym.make("multilift/FlyCrane-v1", reward_weights={"alive": 0.3, "position": 0.4},
                   scenario={"base": "hover", "task": {"max_position_error_m": 0.7}})
    u = env.unwrapped
    task = u.task
    assert isinstance(task, TeamTask)
    assert u.observation_layout() is task.layout
    assert u.reward_weights == dict(task.reward_weights) and task.reward_weights["alive"] == 0.3
    _, low, high = task.scaling()
    np.testing.assert_array_equal(u.observation_space.low, low.astype(np.float32))
    np.testing.assert_array_equal(u.observation_space.high, high.astype(np.float32))
    assert task.max_tracking_error_m == 0.7
    assert task.duration_s == u.scenario.task.duration_s
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    terms = task.reward_terms(u._kernel.scalars[u._k].tolist())
    assert terms == {k: info[k] for k in terms}
    assert reward == pytest.approx(sum(terms.values()))
    assert task.termination(u._kernel.scalars[u._k]) is info["termination"] is None
    env.close()
