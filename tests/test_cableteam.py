"""``multilift/CableTeam-v1``: teams of 2 to 8 quadrotors on a point mass or a plate.

The API checkers, zero-action hovers, the generalised backstepping (and the ACTS numbers
it reproduces on the ACTS team), the analytic backend against MuJoCo, the batch, the
multi-agent forms and the benchmark.
"""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import multilift  # noqa: F401  (registers the ids)
from multilift.configs.cableteam_schema import load_team_spec, team_system_config
from multilift.configs.schema import load_system_config
from multilift.controllers.pair_backstepping import PairBackstepping
from multilift.controllers.registry import get_controller_spec
from multilift.envs import parallel_env, parallel_vec_env
from multilift.envs.models.cable_team import PlateTeamModel, PointLoadTeamModel
from multilift.evaluation.episodes import run_episode
from multilift.evaluation.policies import ControllerPolicy
from multilift.evaluation.runner import run_benchmark

pytestmark = pytest.mark.integration

ID = "multilift/CableTeam-v1"
TEAMS = [(n, load) for load in ("point_mass", "rigid_body") for n in (2, 4, 6)]
#: 1 s of hover with the team still (a long task: no time limit inside the window).
STILL = {"base": "hover", "task": {"kind": "hover", "duration_s": 30.0}}


def _make(n, load, **kwargs):
    return gym.make(ID, n_quadrotors=n, load=load, **kwargs)


def _load_error(env):
    state = env.unwrapped.physical_state()
    return float(np.linalg.norm(state["load_pos"] - env.unwrapped.home[:3]))


def test_generated_team_is_symmetric_and_bad_input_names_the_field():
    for n, load in TEAMS:
        cfg = team_system_config(load_team_spec(n_quadrotors=n, load=load))
        assert cfg.n_quadrotors == cfg.m_cables == n
        assert cfg.load_dof == (6 if load == "rigid_body" else 3)
    env = _make(6, "rigid_body", cable_angle_deg=30.0).unwrapped
    state = env.physical_state()
    r = state["quad_pos"] - state["load_pos"]
    radius = np.hypot(r[:, 0], r[:, 1])
    assert np.ptp(radius) < 0.05 and np.ptp(r[:, 2]) < 0.05  # +-2 cm, +-2 deg start
    assert env.observation_space.shape == (3 * (6 + 12) + 9 * 6 + 3,)
    for kwargs, field in (({"n_quadrotors": 9}, "n_quadrotors"), ({"load": "box"}, "load"),
                          ({"cable_angle_deg": 0.0}, "cable_angle_deg"),
                          ({"config": {"plate_radius": -1.0}}, "plate_radius")):
        with pytest.raises(ValueError, match=field):
            gym.make(ID, **kwargs)
    with pytest.raises(ValueError, match="quadrotors 0 and 1"):  # too close to fly
        gym.make(ID, n_quadrotors=8, cable_angle_deg=20.0)


def test_acts_team_is_the_acts_config():
    team = team_system_config(load_team_spec(n_quadrotors=3, cable_angle_deg=40.0))
    acts = load_system_config("acts")
    assert team.model_dump(exclude={"name"}) == acts.model_dump(exclude={"name"})


@pytest.mark.parametrize(("n", "load"), TEAMS)
def test_gymnasium_check_env(n, load):
    check_env(_make(n, load).unwrapped, skip_render_check=True)


def test_gymnasium_check_env_analytic():
    check_env(_make(4, "rigid_body", fidelity="analytic").unwrapped, skip_render_check=True)


@pytest.mark.parametrize(("n", "load"), TEAMS)
def test_pettingzoo_parallel_api(n, load):
    env = parallel_env("CableTeam", n_quadrotors=n, load=load)
    assert env.possible_agents == [f"quad_{i}" for i in range(n)]
    parallel_api_test(env, num_cycles=60)


@pytest.mark.parametrize("level", ["velocity", "thrust_vector"])
@pytest.mark.parametrize(("n", "load"), TEAMS)
def test_zero_action_survives_a_full_hover_episode(n, load, level):
    env = _make(n, load, action_level=level)
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, np.float32)
    while True:
        _, reward, terminated, truncated, info = env.step(zero)
        assert reward > 0.0
        if terminated or truncated:
            break
    assert info["termination"] == "time_limit" and info["time"] >= 10.0 - 1e-9


@pytest.mark.parametrize("n", [4, 6])
def test_team_backstepping_hovers_within_1cm(n):
    """Measured: final load error < 0.1 mm after 10 s from the +-2 cm start (4 and 6)."""
    result = run_episode("cableteam", "team-backstepping", "cableteam/hover", 0,
                         env_kwargs={"n_quadrotors": n})
    final = np.asarray(result.recorder.position_error[-100:])  # the last second, m
    assert result.metrics["success"] and final.max() < 0.01


def test_team_of_two_hovers_within_1cm():
    """Two cables span a plane: the pair's backstepping moves the load across it by the
    plane's tilt. Measured (seeds 100-109): RMS 5.6 mm mean, 8.8 mm worst (seed 100:
    5.2 mm); the minimum-norm tensions alone left the load swinging across the plane,
    11.4 mm mean, 15.6 mm worst."""
    result = run_episode("cableteam", "team-backstepping", "cableteam/hover-n2", 100)
    final = np.asarray(result.recorder.position_error[-100:])  # the last second, m
    assert result.metrics["success"] and result.metrics["rms_position_error_m"] < 0.01
    assert final.max() < 0.001


def test_pair_backstepping_refuses_bad_gains_and_teams():
    pair = team_system_config(load_team_spec(n_quadrotors=2))
    for gains, field in (({"lateral_pole": 0.0}, "lateral_pole"),
                         ({"lateral_pole": True}, "lateral_pole"), ({"k_q": 1.0}, "k_q")):
        with pytest.raises(ValueError, match=field):
            get_controller_spec("team-backstepping").build(pair, gains)
    with pytest.raises(ValueError, match="team of 2 quadrotors, got 3"):
        PairBackstepping.from_config(PointLoadTeamModel.from_config(
            team_system_config(load_team_spec(n_quadrotors=3))))


def test_team_backstepping_reproduces_the_acts_on_the_acts_team():
    """On the ACTS team (3 quadrotors, 40 deg) the thrusts equal the ACTS backstepping's
    to rounding (W^+ = W^{-1}), and so do the flown numbers."""
    acts = gym.make("multilift/ACTS-v1")
    team = gym.make(ID, n_quadrotors=3, cable_angle_deg=40.0)
    acts.reset(seed=4)
    team.reset(seed=4)
    a_ctrl = get_controller_spec("backstepping").build(acts.unwrapped.nominal_config(), None)
    t_ctrl = get_controller_spec("team-backstepping").build(team.unwrapped.nominal_config(),
                                                            None)
    meas, ref = acts.unwrapped.measurement(), acts.unwrapped.reference()
    np.testing.assert_allclose(t_ctrl.compute(meas, ref), a_ctrl.compute(meas, ref),
                               rtol=0, atol=1e-9)
    # The team's default home is 45 deg: the ACTS team is given by keyword.
    runs = [run_episode("acts", "backstepping", "acts/hover", 0),
            run_episode("cableteam", "team-backstepping", "cableteam/hover", 0,
                        env_kwargs={"n_quadrotors": 3, "cable_angle_deg": 40.0})]
    for key in ("rms_position_error_m", "max_position_error_m", "rms_angle_error_deg",
                "min_capacity_margin"):
        assert runs[1].metrics[key] == pytest.approx(runs[0].metrics[key], rel=1e-6, abs=1e-9)


@pytest.mark.parametrize(("n", "load"), TEAMS)
def test_analytic_agrees_with_mujoco_ideal_thrust(n, load):
    """1 s of the same smooth actions from the same start: every body within 1 mm.

    The actions are open loop, so small (2 % of the range): at 5 % a team of six drifts
    into a quadrotor collision within the second, on both backends alike.
    """
    envs = [_make(n, load, fidelity=f, scenario=STILL) for f in ("analytic", "ideal_thrust")]
    for env in envs:
        env.reset(seed=3)
    phase = np.arange(envs[0].action_space.shape[0])
    gap = 0.0
    for k in range(100):
        action = (0.02 * np.sin(2 * np.pi * 0.7 * 0.01 * k + phase)).astype(np.float32)
        for env in envs:
            assert not any(env.step(action)[2:4])
        a, b = (env.unwrapped.physical_state() for env in envs)
        gap = max(gap, np.abs(a["load_pos"] - b["load_pos"]).max(),
                  np.abs(a["quad_pos"] - b["quad_pos"]).max())
    print(f"n={n} {load}: largest position gap {gap * 1e3:.3f} mm")
    assert gap < 1e-3


@pytest.mark.parametrize("load", ["point_mass", "rigid_body"])
def test_vector_entry_point_equals_single_envs(load):
    kwargs = {"n_quadrotors": 4, "load": load, "action_level": "velocity"}
    venv = gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
    singles = [gym.make(ID, **kwargs) for _ in range(2)]
    obs, _ = venv.reset(seed=7)
    np.testing.assert_array_equal(obs, np.stack([e.reset(seed=7 + i)[0]
                                                 for i, e in enumerate(singles)]))
    rng = np.random.default_rng(1)
    for _ in range(20):
        actions = (0.2 * rng.uniform(-1, 1, (2, 12))).astype(np.float32)
        obs, rewards, *_ = venv.step(actions)
        results = [e.step(a) for e, a in zip(singles, actions, strict=True)]
        np.testing.assert_array_equal(obs, np.stack([r[0] for r in results]))
        np.testing.assert_array_equal(rewards, [r[1] for r in results])
    venv.close()


def test_parallel_vec_env_has_n_agents():
    vec = parallel_vec_env("CableTeam", 2, n_quadrotors=6, load="rigid_body")
    obs, _ = vec.reset(seed=0)
    # k = 6 + 2n = 18 coordinates: 3k + 9n + 3 = 111 entries of the team's observation.
    assert obs.shape == (2, 6, vec.obs_dim) and vec.state().shape == (2, 111)
    obs, rew, term, trunc, _ = vec.step(np.zeros((2, 6, 3)))
    assert rew.shape == (2, 6) and not term.any() and not trunc.any()


def test_kernel_and_model_coordinates_agree_on_the_plate():
    env = _make(4, "rigid_body").unwrapped
    env.reset(seed=2)
    for _ in range(10):
        env.step(env.action_space.sample() * 0.3)
    q, _ = env.coordinates(env.physical_state())
    np.testing.assert_allclose(env.true_coordinates(), q, rtol=0, atol=1e-12)
    model = PlateTeamModel.from_config(env.config)
    quads, load_pos, rot = model.poses(q)
    q_again, _ = model.configuration_and_rates(quads, np.zeros((4, 3)), load_pos,
                                               np.zeros(3), rot, np.zeros(3))
    np.testing.assert_allclose(q_again, q, rtol=0, atol=1e-12)


@pytest.mark.parametrize("n", [2, 5])
def test_decentralized_equals_centralized_with_perfect_links(n):
    env = _make(n, "point_mass")
    env.reset(seed=1)
    cfg = env.unwrapped.nominal_config()
    central = ControllerPolicy(get_controller_spec("team-backstepping").build(cfg, None), env)
    decentral = ControllerPolicy(
        get_controller_spec("team-backstepping-decentralized").build(cfg, None), env)
    np.testing.assert_array_equal(central.predict(None)[0], decentral.predict(None)[0])


def test_bench_flies_the_team_and_refuses_the_plate(tmp_path):
    doc = run_benchmark(out_dir=tmp_path, systems=["cableteam"],
                        controllers=["team-backstepping-nc"], scenarios=["cableteam/hover"],
                        seeds=1, progress=False)
    (run,) = doc["runs"]
    assert run["metrics"]["success"] and run["metrics"]["min_capacity_margin"] > 0
    with pytest.raises(ValueError, match="no baseline flies a cable team on a plate"):
        run_episode("cableteam", "team-backstepping", "cableteam/plate-hover", 0)
