"""The observation's named layout: the kernel writes what the table says, views follow it."""

import json

import numpy as np
import pytest

from multilift.envs import parallel_env
from multilift.envs.core.observation_layout import (
    ObservationEntry,
    ObservationLayout,
    first_difference,
    layout_record,
)
from multilift.envs.systems.acts import ACTSEnv
from multilift.envs.systems.flycrane import FlyCraneEnv
from multilift.envs.systems.fpr import FprEnv

pytestmark = pytest.mark.integration

CASES = [(ACTSEnv, {}), (ACTSEnv, {"fidelity": "ideal_thrust", "integral_time_constant_s": 0.5}),
         (ACTSEnv, {"compute_capacity_margin": True, "observe_capacity_margin": True}),
         (FlyCraneEnv, {"fidelity": "ideal_thrust"}), (ACTSEnv, {"fidelity": "analytic"}),
         (FprEnv, {})]


@pytest.mark.parametrize("env_cls, kwargs", CASES)
def test_layout_builds_the_space_and_names_what_the_kernel_writes(env_cls, kwargs):
    env = env_cls(**kwargs)
    layout = env.observation_layout()
    assert layout.size == env.observation_space.shape[0]
    scale, low, high = layout.scaling()
    np.testing.assert_array_equal(env.observation_space.low, low.astype(np.float32))
    np.testing.assert_array_equal(env._kernel.obs_scale, scale)
    obs, _ = env.reset(seed=1)
    meas = env.measurement()
    rel = (meas["quad_pos"] - meas["load_pos"]).ravel()
    quad_position = layout.entry("quad_position")
    np.testing.assert_allclose(obs[layout.indices("quad_position")],
                               np.clip(rel * quad_position.scale, -1.5, 1.5), atol=1e-6)
    np.testing.assert_allclose(obs[layout.indices("load_velocity")], meas["load_vel"],
                               atol=1e-6)
    agent_1 = layout.indices("quad_velocity", 1)
    np.testing.assert_allclose(obs[agent_1], meas["quad_vel"][1], atol=1e-6)
    if "cable_tension" in layout:
        tension = env.physical_state()["cable_tension"]
        np.testing.assert_allclose(obs[layout.indices("cable_tension")],
                                   tension * layout.entry("cable_tension").scale, rtol=1e-5)
    table = env.describe_observation()
    assert all(entry.name in table for entry in layout.entries)
    assert f"({layout.size} float32 values)" in table


def test_layout_record_is_plain_data_sized_from_n():
    env = FlyCraneEnv()
    record = layout_record(env)
    assert json.loads(json.dumps(record)) == record
    n = env.truth.n
    sizes = {entry["name"]: entry["size"] for entry in record}
    assert sizes["pair_angle_error"] == n and sizes["thrust_axis"] == 3 * n
    ends = [entry["offset"] + entry["size"] for entry in record]
    assert [entry["offset"] for entry in record] == [0] + ends[:-1]
    assert ends[-1] == env.observation_space.shape[0]


def test_local_views_are_the_layouts_entries_by_owner():
    env = parallel_env("FlyCrane", integral_time_constant_s=0.5)
    obs, _ = env.reset(seed=2)
    layout = env.env.observation_layout()
    team = env.state()
    for i, agent in enumerate(env.possible_agents):
        local = obs[agent]
        expected = np.concatenate([
            team[layout.indices("load_position_error")],
            team[layout.indices("load_attitude_error")],
            team[layout.indices("pair_angle_error", i)]])
        np.testing.assert_array_equal(local[:7], expected)
        tail = team[layout.indices("position_error_integral")]
        np.testing.assert_array_equal(local[-3:], tail)


def test_a_layout_refuses_bad_tables():
    entry = ObservationEntry("a", 3, 1.0, 1.0, "m", "quadrotor", "")
    with pytest.raises(ValueError, match="repeat"):
        ObservationLayout([entry, entry], 3)
    with pytest.raises(ValueError, match="equal quadrotor blocks"):
        ObservationLayout([entry], 2)
    with pytest.raises(ValueError, match="owner"):
        ObservationLayout([ObservationEntry("b", 1, 1.0, 1.0, "m", "pilot", "")], 1)
    with pytest.raises(ValueError, match="relative_to"):
        ObservationLayout([ObservationEntry("b", 3, 1.0, 1.0, "m", "load", "", "c")], 1)


def test_first_difference_names_the_entry():
    a = layout_record(ACTSEnv())
    b = layout_record(ACTSEnv(integral_time_constant_s=0.5))
    assert first_difference(a, a) is None
    said = first_difference(a, b)
    assert said is not None and "'position_error_integral'" in said and "nothing" in said
    c = layout_record(ACTSEnv(fidelity="ideal_thrust", integral_time_constant_s=0.5))
    said = first_difference(b, c)
    assert "'thrust_axis'" in said and "'position_error_integral'" in said


def test_rescaled_layout_replaces_scales_and_keeps_physical_bounds():
    plain = ACTSEnv(fidelity="ideal_thrust")
    scaled = ACTSEnv(fidelity="ideal_thrust", observation_scale={"cable_angle_error": 10.0})
    o_plain, _ = plain.reset(seed=4)
    o_scaled, _ = scaled.reset(seed=4)
    angles = plain.observation_layout().indices("cable_angle_error")
    others = np.setdiff1d(np.arange(o_plain.size), angles)
    np.testing.assert_allclose(o_scaled[angles], 10.0 * o_plain[angles], rtol=1e-6)
    np.testing.assert_array_equal(o_scaled[others], o_plain[others])
    np.testing.assert_allclose(scaled.observation_space.high[angles], 10.0 * np.pi, rtol=1e-6)
    said = first_difference(layout_record(plain), layout_record(scaled))
    assert said is not None and "'cable_angle_error'" in said and "observation_scale" in said
    old_record = [{k: v for k, v in e.items() if k != "scale"} for e in layout_record(plain)]
    assert first_difference(old_record, layout_record(scaled)) is None  # records before scales
    for bad, match in (({"cable_angle_eror": 10.0}, "unknown; allowed"),
                       ({"cable_angle_error": 0.0}, "finite number > 0"),
                       ({"cable_angle_error": float("inf")}, "finite number > 0")):
        with pytest.raises(ValueError, match=match):
            ACTSEnv(fidelity="ideal_thrust", observation_scale=bad)


def test_bench_policy_refuses_a_policy_of_another_layout_by_name():
    import multilift  # noqa: F401 - registers the ids
    from multilift.evaluation.policies import PolicyRun

    trained = layout_record(ACTSEnv(integral_time_constant_s=0.5))
    run = PolicyRun("policy:x", object(), "multilift/ACTS-v1", {}, None,
                    {"observation_layout": trained})
    with pytest.raises(ValueError, match="position_error_integral"):
        run.make_env()
    old = PolicyRun("policy:old", object(), "multilift/ACTS-v1", {}, None, {})
    old.make_env().close()  # an old record (no layout) is not checked
    same = PolicyRun("policy:same", object(), "multilift/ACTS-v1",
                     {"integral_time_constant_s": 0.5}, None, {"observation_layout": trained})
    same.make_env().close()


def test_a_system_must_declare_coordinates_that_make_its_angle_mask():
    class Undeclared(ACTSEnv):
        observation_coordinates = ()

    with pytest.raises(ValueError, match="observation_coordinates"):
        Undeclared()
