"""The batched fast path steps the same physics as N single envs, bit for bit."""

import gymnasium as gym
import numpy as np
import pytest

import multilift  # noqa: F401
from multilift.controllers.registry import get_controller_spec
from multilift.evaluation.policies import ControllerPolicy

pytestmark = pytest.mark.integration

CASES = [
    ("multilift/ACTS-v1", "backstepping", "acts/trig-50hz-noise", "rigid_body"),
    ("multilift/ACTS-v1", "backstepping", "acts/hover", "ideal_thrust"),
    ("multilift/FlyCrane-v1", "robust-kinematic", "flycrane/hover", "rigid_body"),
]


@pytest.mark.parametrize(("env_id", "controller", "scenario", "fidelity"), CASES)
def test_batched_equals_single_envs(env_id, controller, scenario, fidelity):
    n, steps = 3, 60
    spec = get_controller_spec(controller)
    kwargs = {"scenario": scenario, "fidelity": fidelity, "action_level": spec.action_level}
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    singles = [gym.make(env_id, **kwargs) for _ in range(n)]
    obs, _ = venv.reset(seed=11)
    single_obs = np.stack([env.reset(seed=11 + i)[0] for i, env in enumerate(singles)])
    np.testing.assert_array_equal(obs, single_obs)
    policies = [ControllerPolicy(spec.build(env.unwrapped.nominal_config(), None), env)
                for env in singles]
    for _ in range(steps):
        actions = np.stack([p.predict(None)[0] for p in policies])
        obs, rewards, term, trunc, _ = venv.step(actions)
        results = [env.step(a) for env, a in zip(singles, actions, strict=True)]
        np.testing.assert_array_equal(obs, np.stack([r[0] for r in results]))
        np.testing.assert_allclose(rewards, [r[1] for r in results], rtol=0, atol=1e-12)
        assert not term.any() and not trunc.any()
    batched_qpos = np.stack([e.sim.data.qpos for e in venv.unwrapped.envs])
    single_qpos = np.stack([env.unwrapped.sim.data.qpos for env in singles])
    np.testing.assert_array_equal(batched_qpos, single_qpos)
    venv.close()


def test_autoreset_next_step():
    venv = gym.make_vec("multilift/ACTS-v1", num_envs=2, vectorization_mode="vector_entry_point",
                        scenario={"base": "hover", "task": {"kind": "hover", "duration_s": 0.05}})
    venv.reset(seed=0)
    actions = np.zeros((2, 9), dtype=np.float32)
    truncated_seen = False
    for _ in range(5):
        obs, rewards, term, trunc, info = venv.step(actions)
        if truncated_seen:
            # The step after an episode ended is the reset step: zero reward, not done.
            assert np.all(rewards == 0) and not term.any() and not trunc.any()
            assert np.all(info["time"] >= 0)
            break
        truncated_seen = bool(trunc.all())
    assert truncated_seen


@pytest.mark.parametrize("mode", ["next_step", "NEXT_STEP", "SameStep", "same_step"])
def test_crashes_counted_from_info_equal_terminations(mode):
    """Each crash appears once in info["termination"] and once in terminated: the reset
    step's info (NEXT_STEP) describes the new episode, not one more step of the dead one."""
    n = 4
    venv = gym.make_vec("multilift/ACTS-v1", num_envs=n, vectorization_mode="vector_entry_point",
                        scenario="acts/hover", action_level="velocity", autoreset_mode=mode)
    venv.reset(seed=3)
    rng = np.random.default_rng(0)
    crashes_info = crashes_terminated = resets_checked = 0
    previous_done = np.zeros(n, dtype=bool)
    for _ in range(120):
        obs, _, term, trunc, info = venv.step(rng.uniform(-1, 1, (n, 9)))
        reasons = info["termination"]
        crashes_info += sum(1 for r in reasons if r is not None and r.startswith("crash"))
        crashes_terminated += int(term.sum())
        if venv.unwrapped.metadata["autoreset_mode"].value == "NextStep":
            for e in np.flatnonzero(previous_done):
                assert reasons[e] is None and info["time"][e] == 0.0
                resets_checked += 1
            previous_done = term | trunc
    assert crashes_terminated > 0
    assert crashes_info == crashes_terminated
    if "next" in mode.lower():
        assert resets_checked > 0


def test_bad_actions_raise():
    venv = gym.make_vec("multilift/ACTS-v1", num_envs=2, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="actions shape"):
        venv.step(np.zeros((3, 9)))
    with pytest.raises(ValueError, match="NaN"):
        venv.step(np.full((2, 9), np.nan))
