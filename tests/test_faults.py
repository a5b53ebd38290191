"""Agent faults declared in scenarios: motor gears, lost links, biased sensors, metrics."""

import gymnasium as gym
import numpy as np
import pytest

from multilift.envs.core.scenario import load_scenario
from multilift.evaluation.episodes import run_episode

MOTOR = {"base": "hover", "task": {"kind": "hover", "duration_s": 0.3},
         "faults": [{"kind": "motor", "quadrotor": 1, "start_time_s": 0.1,
                     "thrust_scale": 0.5}]}


def test_motor_fault_scales_only_its_quadrotors_gears_from_its_start_until_reset():
    env = gym.make("multilift/ACTS-v1", scenario=MOTOR).unwrapped
    env.reset(seed=0)
    gear0 = env.sim.model.actuator_gear.copy()
    rows = env.faults.actuators[1]
    zero = np.zeros(env.action_space.shape, np.float32)
    while env.sim.data.time < 0.1 - 1e-9:
        env.step(zero)
        np.testing.assert_array_equal(env.sim.model.actuator_gear, gear0)
    env.step(zero)
    gear = env.sim.model.actuator_gear
    np.testing.assert_allclose(gear[rows], 0.5 * gear0[rows])
    others = np.setdiff1d(np.arange(gear.shape[0]), rows)
    np.testing.assert_array_equal(gear[others], gear0[others])
    env.reset(seed=0)
    np.testing.assert_array_equal(env.sim.model.actuator_gear, gear0)


def test_batched_env_applies_motor_faults_like_single_envs():
    venv = gym.make_vec("multilift/ACTS-v1", num_envs=2, vectorization_mode="vector_entry_point",
                        scenario=MOTOR)
    single = gym.make("multilift/ACTS-v1", scenario=MOTOR)
    obs_v, _ = venv.reset(seed=3)
    obs_s, _ = single.reset(seed=3)
    zero = np.zeros(single.action_space.shape, np.float32)
    for _ in range(25):
        obs_v, *_ = venv.step(np.zeros((2,) + zero.shape, np.float32))
        obs_s, *_ = single.step(zero)
    np.testing.assert_array_equal(obs_v[0], obs_s)


def test_bad_faults_are_refused():
    with pytest.raises(ValueError, match="end_time_s"):
        load_scenario({"faults": [{"kind": "comm", "start_time_s": 2, "end_time_s": 1}]},
                      "acts")
    with pytest.raises(ValueError, match="quadrotor 5"):
        gym.make("multilift/ACTS-v1", scenario={"faults": [{"kind": "motor", "quadrotor": 5}]})


def test_fault_metrics_and_what_each_fault_hits():
    motor = run_episode("acts", "backstepping", "acts/fault-motor", 0).metrics
    assert motor["fault_time_s"] == 4.0 and not motor["crashed"]
    assert motor["rms_position_error_after_fault_m"] > 0.02  # the weakened quad sags
    hover = run_episode("acts", "backstepping", "acts/hover", 0).metrics
    assert hover["rms_position_error_after_fault_m"] is None
    # Lost links hurt the communicating baseline only; the centralized one has none.
    comm_c = run_episode("acts", "backstepping-decentralized", "acts/fault-comm", 0).metrics
    comm_0 = run_episode("acts", "backstepping", "acts/fault-comm", 0).metrics
    assert comm_c["rms_position_error_after_fault_m"] > 5 * comm_0[
        "rms_position_error_after_fault_m"]
    # A biased own sensor moves the decentralized team; the centralized mocap is not it.
    sens_d = run_episode("acts", "backstepping-decentralized", "acts/fault-sensor", 0).metrics
    sens_c = run_episode("acts", "backstepping", "acts/fault-sensor", 0).metrics
    assert sens_d["rms_position_error_after_fault_m"] > 1e-3 > sens_c[
        "rms_position_error_after_fault_m"]
