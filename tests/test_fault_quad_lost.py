"""Loss of a quadrotor on teams of four and six: scenarios, margins, the informed baseline."""

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import multilift  # noqa: F401 - registers the ids
from multilift.configs.cableteam_schema import load_team_spec, team_system_config
from multilift.controllers.registry import get_controller_spec
from multilift.controllers.team_backstepping_informed import InformedTeamBackstepping
from multilift.envs.core.scenario import load_scenario, scenario_names, scenario_system
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.cable_team import PointLoadTeamModel
from multilift.envs.models.lost_quadrotor import (
    live_team,
    respread_azimuths,
    static_margin_after_loss,
)
from multilift.envs.models.reference import Reference
from multilift.evaluation.fault_metrics import LostQuadrotorRecorder

SCENARIOS = ("cableteam4/fault-quad-lost", "cableteam6/fault-quad-lost")


def _env(scenario: str, **kwargs):
    return gym.make("multilift/CableTeam-v1", scenario=scenario,
                    action_level="thrust_vector", **kwargs).unwrapped


def _team(n: int, mass: float) -> CableSystemModel:
    spec = load_team_spec(None, n_quadrotors=n, load_mass=mass)
    return CableSystemModel.from_config(team_system_config(spec))


@pytest.mark.parametrize("name", SCENARIOS)
def test_scenario_builds_with_a_positive_margin_after_the_loss(name):
    assert name in scenario_names("cableteam") and scenario_system(name) == "cableteam"
    env = _env(name)
    n = int(name[len("cableteam")])
    assert env.truth.n == n
    env.reset(seed=100)
    rec = LostQuadrotorRecorder.for_env(env)
    assert rec is not None and rec.static_n > 0.0
    assert rec.home_shape_n < rec.static_n  # spreading the live cables evenly helps


@pytest.mark.parametrize("name", SCENARIOS)
def test_fault_time_and_quadrotor_are_drawn_in_the_window_and_seeded(name):
    env = _env(name)
    draws = []
    for seed in range(100, 110):
        env.reset(seed=seed)
        (fault,) = env.faults.episode
        assert 3.0 <= fault.start_time_s <= 6.0 and 0 <= fault.quadrotor < env.truth.n
        assert fault.thrust_scale == 0.0
        draws.append((fault.start_time_s, fault.quadrotor))
    env.reset(seed=100)
    assert (env.faults.episode[0].start_time_s, env.faults.episode[0].quadrotor) == draws[0]
    assert len(set(draws)) == len(draws) and len({q for _, q in draws}) > 1


def test_the_drawn_quadrotor_loses_its_thrust_at_the_drawn_time():
    env = _env({"base": "cableteam4/fault-quad-lost", "faults": [
        {"kind": "motor", "quadrotor": None, "thrust_scale": 0.0,
         "random": {"start_time_s": [0.05, 0.1], "quadrotor": True}}]})
    env.reset(seed=3)
    fault = env.faults.episode[0]
    zero = np.zeros(env.action_space.shape, np.float32)
    while env.sim.time < fault.start_time_s - 1e-9:
        assert not env.faults.lost.any()
        env.step(zero)
    env.step(zero)
    assert np.flatnonzero(env.faults.lost).tolist() == [fault.quadrotor]


def test_bad_fault_windows_and_team_sizes_name_the_field():
    with pytest.raises(ValueError, match=r"faults\[0\]\.random\.start_time_s.*duration_s"):
        load_scenario({"base": "cableteam4/fault-quad-lost", "faults": [
            {"kind": "motor", "random": {"start_time_s": [3.0, 12.0]}}]}, "cableteam")
    with pytest.raises(ValueError, match=r"faults\.random\.start_time_s"):
        load_scenario({"faults": [{"kind": "motor", "random": {"start_time_s": [6, 3]}}]},
                      "cableteam")
    with pytest.raises(ValueError, match=r"faults\[0\]\.start_time_s"):
        load_scenario({"task": {"duration_s": 2.0}, "faults": [
            {"kind": "motor", "start_time_s": 2.0}]}, "cableteam")
    with pytest.raises(ValueError, match="n >= 4"):
        live_team(_team(3, 0.3), 0)
    with pytest.raises(ValueError, match="lost=4"):
        live_team(_team(4, 0.3), 4)


@settings(max_examples=30, deadline=None)
@given(n=st.integers(4, 8), lost=st.integers(0, 7), turn=st.floats(-np.pi, np.pi))
def test_respread_azimuths_are_even_ordered_and_near(n, lost, turn):
    lost %= n
    phi = turn + 2.0 * np.pi * np.arange(n) / n
    new = respread_azimuths(phi, lost)
    live = np.delete(phi, lost)
    assert np.all(np.abs(new - live) <= np.pi + 1e-9)
    gaps = np.angle(np.exp(1j * np.diff(np.append(new, new[0] + 2.0 * np.pi))))
    np.testing.assert_allclose(np.mod(gaps, 2.0 * np.pi), 2.0 * np.pi / (n - 1), atol=1e-9)
    # symmetric about the azimuth opposite the lost cable
    offsets = np.angle(np.exp(1j * (new - phi[lost] - np.pi)))
    assert abs(np.sum(offsets)) < 1e-9


def test_home_shape_of_a_four_team_leaves_no_margin_and_the_spread_one_does():
    team = _team(4, 0.3)
    phi, theta = 2.0 * np.pi * np.arange(4) / 4, np.deg2rad(45.0)
    assert static_margin_after_loss(team, phi, theta, 1, respread=False) <= 1e-9
    assert static_margin_after_loss(team, phi, theta, 1, respread=True) > 1.0
    # heavier loads leave less margin
    heavy = _team(4, 0.65)
    assert (static_margin_after_loss(heavy, phi, theta, 1)
            < static_margin_after_loss(team, phi, theta, 1))


def _informed(n: int = 4) -> tuple[InformedTeamBackstepping, PointLoadTeamModel]:
    cfg = team_system_config(load_team_spec(None, n_quadrotors=n))
    model = PointLoadTeamModel.from_config(cfg)
    return InformedTeamBackstepping.from_config(model, cfg.quadrotor.max_thrust), model


def test_informed_baseline_before_a_fault_is_the_team_backstepping():
    env = _env("cableteam4/fault-quad-lost")
    env.reset(seed=1)
    cfg = env.nominal_config()
    informed = get_controller_spec("team-backstepping-informed").build(cfg, None)
    team = get_controller_spec("team-backstepping").build(cfg, None)
    meas, ref = env.measurement(), env.reference()
    np.testing.assert_array_equal(informed.compute(meas, ref), team.compute(meas, ref))


def test_informed_baseline_refuses_bad_reports_and_batches_after_a_fault():
    ctrl, model = _informed()
    with pytest.raises(ValueError, match=r"notify_fault\(4\).*0\.\.3"):
        ctrl.notify_fault(4)
    ctrl.notify_fault(2)
    ctrl.notify_fault(2)  # the same report again is ignored
    with pytest.raises(ValueError, match="already lost"):
        ctrl.notify_fault(1)
    ref = Reference(0.0, np.zeros((2, model.size)), np.zeros((2, model.size)),
                    np.zeros((2, model.size)))
    batch = {"quad_pos": np.zeros((2, 4, 3)), "quad_vel": np.zeros((2, 4, 3)),
             "load_pos": np.zeros((2, 3)), "load_vel": np.zeros((2, 3))}
    with pytest.raises(ValueError, match="one copy"):
        ctrl.compute(batch, ref)
    ctrl.reset()
    assert ctrl.lost is None
    with pytest.raises(ValueError, match="reshape_time_s"):
        InformedTeamBackstepping(model, ctrl.team.k_p, ctrl.team.k_d, 18.0, reshape_time_s=0.0)


def test_informed_baseline_is_told_of_the_loss_and_flies_the_live_team():
    """In flight: told at the fault, it flies the three others; the load holds while the
    lost quadrotor falls on its slack cable (0.4 s here, before the cable catches it)."""
    from multilift.evaluation.episodes import run_episode

    scenario = {"base": "cableteam4/fault-quad-lost", "task": {"duration_s": 0.5},
                "faults": [{"kind": "motor", "quadrotor": None, "thrust_scale": 0.0,
                            "random": {"start_time_s": [0.05, 0.1], "quadrotor": True}}]}
    res = run_episode("cableteam", "team-backstepping-informed", scenario, seed=5)
    m = res.metrics
    assert not m["crashed"] and m["success"]
    assert 0.05 <= m["fault_time_s"] <= 0.1 and m["gamma_after_fault_static_n"] > 0
    assert m["rms_position_error_after_fault_m"] < 0.02
    assert m["min_gamma_after_fault_n"] is not None
    tension = np.asarray(res.recorder.tension)
    after = np.asarray(res.recorder.time) > m["fault_time_s"] + 0.1
    assert np.all(tension[after][:, m["fault_quadrotor"]] < 1e-3)  # it falls, slack
    live = np.delete(np.arange(4), m["fault_quadrotor"])
    assert np.all(tension[after][:, live].sum(axis=1) > 3.0)  # the others hold the 0.3 kg
