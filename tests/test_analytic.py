"""The analytic backend (``fidelity="analytic"``): statics, energy, MuJoCo agreement (rotor
saturation, slack and taut cables), batch equals single, and the API a user meets."""

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from pettingzoo.test import parallel_api_test, parallel_seed_test

import multilift  # noqa: F401  (registers the ids)
from multilift.configs.schema import SystemConfig, load_system_config
from multilift.envs import parallel_env
from multilift.envs.analytic.dynamics import N_SCRATCH, accelerations, energy, x_offsets
from multilift.envs.analytic.period import run_period
from multilift.envs.analytic.simulation import AnalyticSimulation
from multilift.envs.models.acts import ACTSModel
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.rotations import quats_to_rots
from multilift.evaluation.episodes import run_episode

IDS = {"acts": "multilift/ACTS-v1", "flycrane": "multilift/FlyCrane-v1"}
LEVELS = {"acts": "thrust_vector", "flycrane": "velocity"}
STILL = {"kind": "hover", "duration_s": 30.0}


def _make(system, fidelity="analytic", **kwargs):
    kwargs.setdefault("action_level", LEVELS[system])
    return gym.make(IDS[system], fidelity=fidelity, **kwargs)


@pytest.mark.parametrize("system", ["acts", "flycrane"])
def test_tensions_at_trim_are_the_static_tensions(system):
    """At rest under the trim thrusts, the constraint solve gives the model's statics."""
    env = _make(system)
    _, info = env.reset(seed=4)  # a perturbed start, held by its own static thrusts
    u = env.unwrapped
    st = u.physical_state()
    rot = quats_to_rots(st["load_quat"])
    dirs = u.truth.cable_directions(st["quad_pos"], st["load_pos"], rot)
    static = u.truth.static_tensions(dirs, rot)
    np.testing.assert_allclose(info["cable_tension"], static, rtol=1e-9, atol=1e-9)
    assert np.all(static > 0)


def test_any_team_the_config_describes_holds_at_its_statics():
    """Four quadrotors, eight cables in pairs, a rigid square plate (m = 8 > d = 6): under
    the statics' minimum-norm tensions the constraint solve returns them, and nothing moves."""
    data = load_system_config("flycrane").model_dump()
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * 0.3
    data["n_quadrotors"] = 4
    data["cables"] = [{"quadrotor": i, "length": 1.2,
                       "anchor": [*corners[(i + k) % 4], 0.0]} for i in range(4) for k in (0, 1)]
    quad_pos = np.array([[*(corners[i] + corners[(i + 1) % 4]), 1.0]
                         for i in range(4)]) + [0.0, 0.0, 1.0]
    data["home"] = {"kind": "positions", "load_position": [0.0, 0.0, 1.0],
                    "quad_positions": quad_pos.tolist()}
    cfg = SystemConfig.model_validate(data)
    model = CableSystemModel.from_config(cfg)
    # Lengths from the configuration itself, so every cable is exactly taut.
    lengths = np.linalg.norm(model.cable_vectors(quad_pos, np.array([0.0, 0.0, 1.0])), axis=1)
    for cable, length in zip(data["cables"], lengths, strict=True):
        cable["length"] = float(length)
    cfg = SystemConfig.model_validate(data)
    model = CableSystemModel.from_config(cfg)
    u = model.cable_directions(quad_pos, np.array([0.0, 0.0, 1.0]), np.eye(3))
    tensions = model.static_tensions(u, np.eye(3))
    thrust = model.thrust_vectors(tensions, u)
    sim = AnalyticSimulation(cfg, quad_pos, np.array([0.0, 0.0, 1.0]), np.array([1.0, 0, 0, 0]))
    weight = np.array([0.0, 0.0, cfg.quadrotor.mass * cfg.physics.gravity])
    sim.reset(external_forces=weight - thrust)
    np.testing.assert_allclose(sim.physical_state()["cable_tension"], tensions, rtol=1e-9,
                               atol=1e-9)
    start = sim.physical_state()
    zeros = np.zeros((4, 3))
    run_period(sim.x, sim.constants, 4, 8, 600, 0, thrust, zeros, sim._params, sim._mixer_inv,
               sim.layout.adr, sim._observer, sim.timestep, cfg.physics.gravity, sim.saturated)
    end = sim.physical_state()
    for key in ("quad_pos", "load_pos", "load_quat"):
        np.testing.assert_allclose(end[key], start[key], atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(angles=st.lists(st.floats(0.35, 1.0), min_size=3, max_size=3),
       azimuth=st.floats(-0.3, 0.3), rates=st.lists(st.floats(-0.5, 0.5), min_size=9,
                                                    max_size=9),
       thrust=st.lists(st.floats(-4.0, 4.0), min_size=9, max_size=9))
def test_accelerations_are_the_paper_dgm(angles, azimuth, rates, thrust):
    """On the constraint manifold the solve gives the ACTS paper's DGM, D^-1 (f - G).

    Any cable angles (20-57 deg from the vertical), rates and thrusts (trim plus up to
    4 N per axis) under which every cable pulls: the load and quadrotor accelerations
    equal ``ACTSModel.forward_dynamics`` (and J^-1 Xdd + c for the quadrotors), the
    tensions ``ACTSModel.tensions``.
    """
    cfg = load_system_config("acts")
    model = ACTSModel.from_config(cfg)
    X = np.concatenate([[0.0, 0.0, 1.5], np.ravel([[azimuth + 2.0944 * i, angles[i]]
                                                     for i in range(3)])])
    X_dot = np.asarray(rates)
    quad_pos = model.quad_positions(X)
    quad_vel = (model.jacobian_inverse(X) @ X_dot).reshape(3, 3)
    f = np.tile([0.0, 0.0, 14.0], 3) + np.asarray(thrust)
    X_ddot = model.forward_dynamics(X, X_dot, f.reshape(3, 3))
    # The DGM holds while every cable pulls; where it asks a cable to push, the solve lets
    # that cable go slack instead (the complementarity tests), so such draws are not its.
    assume(np.all(model.tensions(X, X_ddot) > 1e-6))
    sim = AnalyticSimulation(cfg, quad_pos, X[:3], np.array([1.0, 0, 0, 0]))
    sim.reset(quad_pos, X[:3], quad_velocities=quad_vel, load_velocity=X_dot[:3])
    o = x_offsets(3, 3)
    sim.x[o[7]: o[7] + 9] = f
    acc = np.empty((5, 3))
    assert accelerations(sim.x, sim.constants, 3, 3, acc, np.empty((N_SCRATCH, 3, 3)),
                         np.empty((3, 3)), np.empty(3), np.empty((3, 3)))
    np.testing.assert_allclose(acc[3], X_ddot[:3], rtol=1e-7, atol=1e-7)
    quad_acc = model.jacobian_inverse(X) @ X_ddot + model.c(X, X_dot)
    np.testing.assert_allclose(acc[:3].ravel(), quad_acc, rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(sim.x[o[8]: o[8] + 3], model.tensions(X, X_ddot), rtol=1e-7,
                               atol=1e-7)


@pytest.mark.parametrize("system", ["acts", "flycrane"])
def test_trim_action_holds_the_home_configuration(system):
    """With no start perturbation the zero (trim) action keeps everything still for 1 s."""
    noise = [0.0] * 9  # ACTS X and Fly-Crane q both have 9 coordinates
    env = _make(system, scenario={"base": "hover", "task": {**STILL, "initial_noise": noise}})
    _, info0 = env.reset(seed=0)
    start = env.unwrapped.physical_state()
    for _ in range(100):
        _, _, terminated, _, info = env.step(np.zeros(env.action_space.shape, np.float32))
        assert not terminated
    end = env.unwrapped.physical_state()
    for key in ("quad_pos", "load_pos"):
        np.testing.assert_allclose(end[key], start[key], atol=1e-9)
    np.testing.assert_allclose(info["cable_tension"], info0["cable_tension"], rtol=1e-6)


def _spinning(system):
    """The home configuration in free fall, spinning rigidly about the vertical at 3 rad/s."""
    cfg = load_system_config(system)
    env = _make(system)
    u = env.unwrapped
    quad_pos, load_pos, load_quat = u._positions_from_coordinates(u.home, cfg)
    sim = AnalyticSimulation(cfg, quad_pos, load_pos, load_quat)
    w = np.array([0.0, 0.0, 3.0])
    centre = load_pos  # the team is symmetric about the vertical through the load
    sim.reset(quad_pos, load_pos, load_quat,
              quad_velocities=np.cross(w, quad_pos - centre), load_velocity=np.zeros(3))
    o_lw = x_offsets(sim.n, sim.m)[6]
    if cfg.load_dof == 6:
        sim.x[o_lw: o_lw + 3] = quats_to_rots(load_quat).T @ w
    return sim


@pytest.mark.parametrize("system", ["acts", "flycrane"])
def test_energy_is_conserved_without_thrust_work(system):
    """Zero thrust, gravity on: the constraint forces do no work, so E stays constant.

    Up to one closed form: in uniform gravity semi-implicit Euler (v += h a, then x += h v)
    loses exactly M g^2 h t / 2 (M the total mass: internal forces cancel, so the centre of
    mass falls as one point integrated that way; its shadow energy E - h M g v_z / 2 is the
    conserved one). What is left, the energy of the spinning team held by its cables, is
    conserved, with a bounded, oscillating error (symplectic; Baumgarte's correction takes
    a little): stated drift below 5e-3 of the kinetic energy over 2 s of free fall
    (measured: ACTS 3.4e-4, Fly-Crane 2.1e-3).
    """
    sim = _spinning(system)
    n, m = sim.n, sim.m
    e0 = energy(sim.x, sim.constants, n, m)
    no_gravity = sim.constants.copy()
    no_gravity[1] = 0.0
    kinetic = energy(sim.x, no_gravity, n, m)
    zeros = np.zeros((n, 3))
    total_mass = n * sim.cfg.quadrotor.mass + sim.cfg.load.mass
    g, h = sim.cfg.physics.gravity, sim.timestep
    drift = []
    for k in range(1, 21):  # 20 periods of 60 steps: 2 s
        ok, least = run_period(sim.x, sim.constants, n, m, 60, 0, zeros, zeros, sim._params,
                               sim._mixer_inv, sim.layout.adr, sim._observer, sim.timestep,
                               sim.cfg.physics.gravity, sim.saturated)
        assert ok and least > 0  # the spin keeps every cable taut
        free_fall_loss = total_mass * g * g * h * (60 * k * h) / 2.0
        drift.append(energy(sim.x, sim.constants, n, m) - e0 + free_fall_loss)
    o_lp = x_offsets(n, m)[3]
    assert sim.x[o_lp + 2] < 1.0 - 0.45 * 9.81 * 2.0**2  # it fell freely for 2 s
    assert kinetic > 1.0  # J: the spin
    print(f"energy drift / kinetic energy: {np.max(np.abs(drift)) / kinetic:.2e}")
    assert np.max(np.abs(drift)) < 5e-3 * kinetic


def _action(kind, k, size, rng, amplitude):
    """Period k's action: ``smooth``, ``random`` (uniform in +-amplitude), ``cut``
    (quadrotor 0's vertical action -1 for 5 periods) or ``drop`` (every vertical action -1
    for 10 periods, then +0.5 for 10)."""
    if kind == "smooth":
        return 0.05 * np.sin(2 * np.pi * 0.7 * 0.01 * k + np.arange(size))
    if kind == "random":
        return rng.uniform(-amplitude, amplitude, size)
    action = np.zeros(size)
    if kind == "cut" and k < 5:
        action[2] = -1.0
    elif kind == "drop" and k < 20:
        action[2::3] = -1.0 if k < 10 else 0.5
    return action


def _replay(system, mujoco="ideal_thrust", steps=100, seed=3, disturbance=None,
            actions="smooth", amplitude=0.1, **analytic_kwargs):
    """Both backends from the same seed (same start) under the same actions
    (:func:`_action`'s kinds); the largest gaps, saturated periods and slack readings."""
    scenario = {"base": "hover", "task": STILL, "disturbance": disturbance or {}}
    envs = {"analytic": _make(system, scenario=scenario, **analytic_kwargs),
            mujoco: _make(system, mujoco, scenario=scenario)}
    for env in envs.values():
        env.reset(seed=seed)
    size = envs["analytic"].action_space.shape[0]
    rng = np.random.default_rng(seed)
    gap = {"pos": 0.0, "load": 0.0, "tension": 0.0, "saturated": {f: 0 for f in envs},
           "slack": {f: 0 for f in envs}}
    for k in range(steps):
        action = _action(actions, k, size, rng, amplitude).astype(np.float32)
        out = {f: env.step(action) for f, env in envs.items()}
        assert not any(o[2] or o[3] for o in out.values()), k
        for f, o in out.items():
            gap["saturated"][f] += int(o[4]["saturated"])
            gap["slack"][f] += int(np.any(o[4]["cable_tension"] < 1e-3))
        a, b = (envs[f].unwrapped.physical_state() for f in ("analytic", mujoco))
        gap["load"] = max(gap["load"], np.abs(a["load_pos"] - b["load_pos"]).max())
        gap["pos"] = max(gap["pos"], gap["load"], np.abs(a["quad_pos"] - b["quad_pos"]).max())
        gap["tension"] = max(gap["tension"],
                             np.abs(a["cable_tension"] - b["cable_tension"]).max())
    gap["final"] = np.concatenate([a["load_pos"], a["load_quat"]])
    return gap


@pytest.mark.parametrize("system", ["acts", "flycrane"])
def test_sim_to_sim_against_mujoco_ideal_thrust(system):
    """1 s of flight: every body within 1 mm of MuJoCo's ``ideal_thrust`` (measured 0.02-0.1 mm).

    The two differ only in the cable: MuJoCo's is a soft constraint (solref time constant
    5 ms, solimp 0.99-0.999) that stretches by a fraction of a millimetre under load, the
    analytic one is exact up to Baumgarte's correction at the same rate; 1 mm is the
    issue's aim and 10 times what the soft cable's stretch accounts for.
    """
    gap = _replay(system)
    assert gap["pos"] < 1e-3
    assert gap["tension"] < 0.05  # N, of tensions of 0.3-3 N


def test_sim_to_sim_under_external_forces_and_torque():
    """Disturbances from 0.3 s (wind on the quadrotors, a force and a torque on the
    platform) act alike on both backends: within 1 mm over 1 s (measured 0.02 mm), while
    they move the platform by millimetres and a tenth of a degree."""
    gap = _replay("flycrane", disturbance={
        "quad_force_n": [0.3, -0.2, 0.0], "load_force_n": [0.0, 0.4, -0.3],
        "load_torque_n_m": [0.0, 0.0, 0.5], "low_level_force_n": [0.1, 0.0, 0.0],
        "start_time_s": 0.3})
    assert gap["pos"] < 1e-3
    calm = _replay("flycrane")
    assert np.abs(gap["final"][:3] - calm["final"][:3]).max() > 3e-3  # m (measured 6 mm)
    assert np.abs(gap["final"][3:] - calm["final"][3:]).max() > 5e-4  # quaternion (1.7e-3)


@pytest.mark.parametrize("system", ["acts", "flycrane"])
def test_attitude_lag_tracks_rigid_body(system):
    """With ``attitude_lag=True`` the point masses, turned by their rotors through the same
    attitude loop, mixer and rotor limits, follow MuJoCo's ``rigid_body`` quadrotors
    within 1 mm over 1 s (measured: ACTS 0.005 mm; without the attitude 32 and 4.4 mm)."""
    gap = _replay(system, "rigid_body", attitude_lag=True)
    assert gap["pos"] < 1e-3


def test_attitude_lag_saturates_its_rotors_as_rigid_body():
    """Random +-0.1 thrust-vector actions for 1 s: MuJoCo's rotors clip at their limit in
    most periods (measured 93 %), and the analytic ones in as many (93 %); the
    loads stay within 10 mm (measured 0.001 mm; a linear attitude lag without rotor
    limits: 75-300 mm)."""
    gap = _replay("acts", "rigid_body", actions="random", amplitude=0.1, attitude_lag=True)
    assert gap["saturated"]["rigid_body"] > 50
    assert abs(gap["saturated"]["analytic"] - gap["saturated"]["rigid_body"]) <= 5
    assert gap["load"] < 1e-2
    assert gap["pos"] < 1e-2


def test_attitude_lag_needs_the_analytic_backend():
    with pytest.raises(ValueError, match="attitude_lag"):
        gym.make("multilift/ACTS-v1", fidelity="rigid_body", attitude_lag=True)


@pytest.mark.parametrize(("system", "controller", "scenario"), [
    ("acts", "backstepping", "acts/trig-50hz"), ("flycrane", "robust-kinematic", "flycrane/hover")])
def test_baselines_fly_the_analytic_backend_as_ideal_thrust(system, controller, scenario):
    """Closed loop, whole episodes: the baselines' RMS load error on the analytic backend
    is MuJoCo ideal_thrust's within 1 % (measured: 0.234 and 0.234 mm on the ACTS
    trajectory, 7.827 and 7.828 mm on the Fly-Crane hover)."""
    extra = {"compute_hinf": False} if system == "flycrane" else {}
    rms = {f: run_episode(system, controller, scenario, 0,
                          env_kwargs={"fidelity": f, **extra}).metrics
           for f in ("analytic", "ideal_thrust")}
    assert not rms["analytic"]["crashed"]
    a, b = (rms[f]["rms_position_error_m"] for f in ("analytic", "ideal_thrust"))
    assert a < 1e-2
    assert abs(a - b) < 0.01 * b


@pytest.mark.parametrize(("system", "actions", "amplitude"), [
    ("acts", "cut", 0.0), ("acts", "drop", 0.0), ("flycrane", "drop", 0.0),
    ("acts", "random", 0.5), ("flycrane", "random", 0.5)])
def test_slack_cables_go_slack_and_taut_again_as_in_mujoco(system, actions, amplitude):
    """A cable pulls or is slack, never pushes: a quadrotor that cuts its thrust, a team
    that drops its load and catches it again, and random +-0.5 actions send cables slack
    and taut again on both backends in as many periods, the episodes fly on (``slack``
    ends none), and every body stays within 5 mm of MuJoCo ``ideal_thrust`` over 1 s."""
    gap = _replay(system, actions=actions, amplitude=amplitude)
    print(f"{system} {actions}: {gap['pos'] * 1e3:.3f} mm, slack periods {gap['slack']}")
    assert gap["slack"]["ideal_thrust"] >= 3
    assert abs(gap["slack"]["analytic"] - gap["slack"]["ideal_thrust"]) <= 3
    assert gap["pos"] < 5e-3


def test_trim_does_not_end_as_slack():
    env = _make("acts")
    env.reset(seed=0)
    info = env.step(np.zeros(9, np.float32))[4]
    assert info["termination"] is None


@pytest.mark.parametrize(("system", "fidelity"), [("acts", "analytic"),
                                                 ("flycrane", "analytic"),
                                                 ("acts", "ideal_thrust")])
def test_batch_equals_single_bit_for_bit(system, fidelity):
    """make_vec copies with seeds s + i equal single envs, through an autoreset.

    With measurement noise: a copy that resets at a step draws no noise for it, as a
    single env would not (the MuJoCo batch too).
    """
    kwargs = {"scenario": {"base": "hover", "task": {"kind": "hover", "duration_s": 0.2},
                           "measurement": {"position_noise_m": 0.002,
                                           "velocity_noise_m_s": 0.01}},
              "action_level": LEVELS[system]}
    num = 3
    venv = gym.make_vec(IDS[system], num_envs=num, vectorization_mode="vector_entry_point",
                        fidelity=fidelity, **kwargs)
    singles = [_make(system, fidelity, **kwargs) for _ in range(num)]
    obs_v, _ = venv.reset(seed=11)
    obs_s = [env.reset(seed=11 + i)[0] for i, env in enumerate(singles)]
    np.testing.assert_array_equal(obs_v, np.stack(obs_s))
    rng = np.random.default_rng(0)
    done = np.zeros(num, dtype=bool)
    resets = 0
    for _ in range(30):  # 0.3 s: every copy ends at 0.2 s and is reset the next step
        actions = (0.03 * rng.standard_normal((num,) + singles[0].action_space.shape)).astype(
            np.float32)
        obs_v, rew_v, term_v, trunc_v, _ = venv.step(actions)
        for e, env in enumerate(singles):
            if done[e]:
                obs, rew, term, trunc = env.reset()[0], 0.0, False, False
                resets += 1
            else:
                obs, rew, term, trunc, _ = env.step(actions[e])
            np.testing.assert_array_equal(obs_v[e], obs)
            assert rew_v[e] == rew and term_v[e] == term and trunc_v[e] == trunc
            done[e] = term or trunc
    assert resets >= num  # every copy went through an autoreset


@pytest.mark.parametrize("name", ["ACTS", "FlyCrane"])
def test_pettingzoo_api_and_seed_on_the_analytic_backend(name):
    kwargs = {"fidelity": "analytic", "action_level": "velocity"}
    parallel_api_test(parallel_env(name, **kwargs), num_cycles=100)
    parallel_seed_test(lambda: parallel_env(name, **kwargs), num_cycles=100)


def test_spaces_are_those_of_rigid_body():
    """A policy moves between backends unchanged: same observation and action spaces."""
    for system in ("acts", "flycrane"):
        a, r = _make(system), _make(system, "rigid_body")
        assert a.observation_space == r.observation_space
        assert a.action_space == r.action_space


def test_gymnasium_check_env_and_copies():
    env = _make("acts")
    check_env(env.unwrapped, skip_render_check=True)
    env.reset(seed=1)
    twin = copy.deepcopy(env.unwrapped)
    again = pickle.loads(pickle.dumps(env.unwrapped))
    action = np.full(9, 0.01, np.float32)
    outs = [e.step(action)[0] for e in (env.unwrapped, twin, again)]
    np.testing.assert_array_equal(outs[0], outs[1])
    np.testing.assert_array_equal(outs[0], outs[2])


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"fidelity": "analytc"}, "fidelity"),
    ({"render_mode": "rgb_array"}, "render_mode"),
    ({"action_level": "rotor"}, "rotor"),
    ({"scenario": "acts/trig-50hz-noise"}, "rate_hz"),
    ({"scenario": {"base": "hover", "randomization": {"payload_mass_scale": [0.9, 1.1]}}},
     "randomization"),
])
def test_what_the_analytic_backend_refuses(kwargs, match):
    kwargs = {"fidelity": "analytic", **kwargs}
    with pytest.raises(ValueError, match=match):
        gym.make("multilift/ACTS-v1", **kwargs)


def test_the_fpr_is_not_a_cable_team():
    with pytest.raises(ValueError, match="kinematic tree"):
        gym.make("multilift/FPR-v1", fidelity="analytic")


def test_no_mujoco_model_or_render():
    env = _make("acts").unwrapped
    with pytest.raises(AttributeError, match="analytic"):
        _ = env.model
    with pytest.raises(RuntimeError, match="analytic"):
        env.render()
