"""Recovery scenarios: the harsh start (bounds, determinism, consistency) and its success."""

from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from multilift.envs.core.harsh_start import draw_harsh_start, start_contacts
from multilift.envs.core.scenario import load_scenario, scenario_system
from multilift.envs.models.rotations import rotation_from_quaternion
from multilift.evaluation.episodes import run_episode
from multilift.evaluation.recovery import (
    RECOVERY_ATTITUDE_DEG,
    RECOVERY_HOLD_S,
    RECOVERY_POSITION_M,
    attitude_error_deg,
    recovery_metrics,
)
from multilift.evaluation.summary import recovery_rate_text, system_table

#: (env id, scenario, slack quadrotors (fewest, most), bound of the initial noise on the
#: load position beside the harsh start's offset, m).
SCENARIOS = [
    ("multilift/ACTS-v1", "acts/recovery", (1, 2), 0.0),
    ("multilift/CableTeam-v1", "cableteam4/recovery", (1, 3), 0.02 * np.sqrt(3.0)),
    ("multilift/FlyCrane-v1", "flycrane/recovery", (1, 2), 0.0),
]
SEEDS = range(8)
#: The taut cables' rest stretch under the soft limit at the start (a few micrometres).
STRETCH_M = 1e-4


def _start(env_id: str, scenario: str, seed: int):
    env = gym.make(env_id, scenario=scenario).unwrapped
    _, info = env.reset(seed=seed)
    return env, env.physical_state(), info


@pytest.mark.parametrize(("env_id", "scenario", "slack_range", "noise_m"), SCENARIOS)
def test_harsh_start_is_within_its_bounds_and_consistent(env_id, scenario, slack_range,
                                                          noise_m):
    harsh = load_scenario(scenario, scenario_system(scenario)).task.harsh_start
    slack_counts = set()
    for seed in SEEDS:
        env, state, info = _start(env_id, scenario, seed)
        target = env.reference().pos[:3]
        assert np.linalg.norm(state["load_pos"] - target) <= (
            harsh.load_offset_max_m + noise_m + 1e-9)
        speeds = np.linalg.norm(np.vstack([state["quad_vel"], state["load_vel"]]), axis=1)
        assert np.all(speeds <= harsh.speed_max_m_s + 1e-9)
        rot = rotation_from_quaternion(state["load_quat"])
        # No contact (the cables' spans are checked below, with the taut ones' stretch).
        found = start_contacts(env.config, state["quad_pos"], state["load_pos"], rot)
        assert [f for f in found if not f.startswith("cable")] == []
        vectors = env.truth.cable_vectors(state["quad_pos"], state["load_pos"], rot)
        spans = np.linalg.norm(vectors, axis=1)
        lengths = env.truth.lengths
        assert np.all(spans <= lengths + STRETCH_M)
        slack_cable = spans < lengths - 1e-3
        owner = env.truth.cable_quad
        slack_quads = {int(i) for i in owner[slack_cable]}
        # A slack quadrotor has all its cables slack; the others' are at their length.
        assert np.all(slack_cable[np.isin(owner, list(slack_quads))])
        assert np.allclose(spans[~slack_cable], lengths[~slack_cable], atol=STRETCH_M)
        slack_counts.add(len(slack_quads))
        # Slack cables pull nothing; taut ones carry their static share from the start.
        tension = np.asarray(info["cable_tension"])
        assert np.all(tension[slack_cable] == 0.0) and np.all(tension[~slack_cable] > 0.0)
        # A taut cable's ends neither part nor close at the start.
        rel = state["quad_vel"][owner] - state["load_vel"]
        unit = vectors / spans[:, None]
        np.testing.assert_allclose(np.sum(rel * unit, axis=1)[~slack_cable], 0.0, atol=1e-3)
    lo, hi = slack_range
    assert slack_counts <= set(range(lo, hi + 1)) and len(slack_counts) > 1


def test_harsh_start_tilts_stay_within_bound_and_reach_toward_it():
    env = gym.make("multilift/ACTS-v1", scenario="acts/recovery").unwrapped
    harsh = env.scenario.task.harsh_start
    quad_pos, load_pos, _ = env._positions_from_coordinates(env.home, env.config)
    thrust = env._static_thrusts(quad_pos, load_pos, np.array([1.0, 0, 0, 0]))
    rng = np.random.default_rng(0)
    angles = []
    for _ in range(50):
        start = draw_harsh_start(harsh, env.config, quad_pos, load_pos, np.eye(3), thrust,
                                 rng)
        angles += [np.rad2deg(Rotation.from_matrix(r).magnitude()) for r in start.tilt]
        # Slack quadrotors are trimmed for hover, the others keep their static share.
        np.testing.assert_allclose(start.thrust[~start.slack], thrust[~start.slack])
        np.testing.assert_allclose(start.thrust[start.slack, 2],
                                   env.config.quadrotor.mass * env.config.physics.gravity)
    assert max(angles) <= harsh.tilt_max_deg + 1e-9 and max(angles) > 0.8 * harsh.tilt_max_deg


def test_rigid_body_quadrotors_start_tilted_from_their_trim_by_at_most_the_bound():
    level = {"base": "recovery", "task": {"harsh_start": {"tilt_max_deg": 0.0}}}
    angles = []
    for seed in SEEDS:
        _, tilted, _ = _start("multilift/ACTS-v1", "acts/recovery", seed)
        _, trim, _ = _start("multilift/ACTS-v1", level, seed)
        # The same draws but the tilt: the same start, each quadrotor turned from its trim.
        np.testing.assert_array_equal(tilted["quad_vel"], trim["quad_vel"])
        for a, b in zip(tilted["quad_quat"], trim["quad_quat"], strict=True):
            rel = rotation_from_quaternion(b).T @ rotation_from_quaternion(a)
            angles.append(np.rad2deg(Rotation.from_matrix(rel).magnitude()))
    assert max(angles) <= 30.0 + 1e-6 and max(angles) > 10.0


@pytest.mark.parametrize(("env_id", "scenario"), [s[:2] for s in SCENARIOS])
def test_harsh_start_is_seeded(env_id, scenario):
    _, a, _ = _start(env_id, scenario, 5)
    _, b, _ = _start(env_id, scenario, 5)
    _, c, _ = _start(env_id, scenario, 6)
    for key in ("quad_pos", "quad_vel", "quad_quat", "load_pos", "load_vel"):
        np.testing.assert_array_equal(a[key], b[key])
    assert not np.allclose(a["load_pos"], c["load_pos"])


def test_batched_copies_draw_the_harsh_start_as_single_envs():
    venv = gym.make_vec("multilift/ACTS-v1", num_envs=2,
                        vectorization_mode="vector_entry_point", scenario="acts/recovery")
    obs_v, _ = venv.reset(seed=3)
    for k in range(2):
        obs_s, _ = gym.make("multilift/ACTS-v1", scenario="acts/recovery").reset(seed=3 + k)
        np.testing.assert_array_equal(obs_v[k], obs_s)


def test_analytic_backend_starts_with_the_slack_cables_slack():
    env = gym.make("multilift/ACTS-v1", scenario="acts/recovery", fidelity="analytic")
    _, info = env.reset(seed=100)
    u = env.unwrapped
    state = u.physical_state()
    spans = np.linalg.norm(u.truth.cable_vectors(state["quad_pos"], state["load_pos"]), axis=1)
    slack = spans < u.truth.lengths - 1e-3
    assert slack.any() and not slack.all()
    tension = np.asarray(info["cable_tension"])
    assert np.all(tension[slack] == 0.0) and np.all(tension[~slack] > 0.0)
    zero = np.zeros(env.action_space.shape, np.float32)
    for _ in range(50):  # the complementarity solve takes the slack cables up as they tauten
        _, _, terminated, _, info = env.step(zero)
        assert not terminated, info["termination"]


def test_bad_harsh_starts_are_refused_naming_the_field():
    with pytest.raises(ValueError, match="slack_shortening"):
        load_scenario({"base": "recovery", "task": {"harsh_start": {
            "slack_shortening": [0.2, 1.0]}}}, "acts")
    with pytest.raises(ValueError, match="slack_quadrotors"):
        load_scenario({"base": "recovery", "task": {"harsh_start": {
            "slack_quadrotors": [2, 1]}}}, "acts")
    env = gym.make("multilift/ACTS-v1", scenario={"base": "recovery", "task": {
        "harsh_start": {"slack_quadrotors": [1, 4]}}})
    with pytest.raises(ValueError, match="slack_quadrotors"):
        env.reset(seed=0)


def _decay(tail_error: float, n: int = 1001):
    """10 s at 100 Hz: an error decaying from 0.5 m, then ``tail_error`` at one period of
    the final window."""
    t = np.linspace(0.0, 10.0, n)
    pos = 0.5 * np.exp(-t)
    pos[np.searchsorted(t, 10.0 - 0.5 * RECOVERY_HOLD_S)] = tail_error
    return t, pos


def test_recovery_success_passes_and_fails_at_its_thresholds():
    t, pos = _decay(0.99 * RECOVERY_POSITION_M)
    ok = recovery_metrics(t, pos, None, crashed=False)
    assert ok["recovered"] and ok["final_max_attitude_error_deg"] is None
    assert ok["final_max_position_error_m"] == pytest.approx(0.99 * RECOVERY_POSITION_M)
    # From ln(0.5 / 0.05) s on, the error stays within 5 cm.
    assert ok["recovery_time_s"] == pytest.approx(np.log(10.0), abs=0.011)
    t, pos = _decay(1.01 * RECOVERY_POSITION_M)
    bad = recovery_metrics(t, pos, None, crashed=False)
    assert not bad["recovered"] and bad["recovery_time_s"] > 10.0 - RECOVERY_HOLD_S
    # Off target just before the final window does not count.
    t, pos = _decay(0.0)
    pos[t < 10.0 - RECOVERY_HOLD_S - 0.01] = 0.3
    assert recovery_metrics(t, pos, None, crashed=False)["recovered"]
    assert not recovery_metrics(t, pos, None, crashed=True)["recovered"]
    short = np.linspace(0.0, 0.5 * RECOVERY_HOLD_S, 50)
    assert not recovery_metrics(short, np.zeros(50), None, crashed=False)["recovered"]


def test_rigid_load_recovery_needs_its_attitude_too():
    t, pos = _decay(0.0)
    att = np.zeros_like(t)
    att[-1] = 0.98 * RECOVERY_ATTITUDE_DEG
    assert recovery_metrics(t, pos, att, crashed=False)["recovered"]
    att[-1] = 1.02 * RECOVERY_ATTITUDE_DEG
    out = recovery_metrics(t, pos, att, crashed=False)
    assert not out["recovered"]
    assert out["final_max_attitude_error_deg"] == pytest.approx(1.02 * RECOVERY_ATTITUDE_DEG)


def test_attitude_error_is_the_angle_between_the_rotations():
    rng = np.random.default_rng(1)
    ref, act = rng.uniform(-0.6, 0.6, (2, 20, 3))
    zyx = [Rotation.from_euler("ZYX", e[:, ::-1]) for e in (ref, act)]  # eta = (phi, theta, psi)
    expected = np.rad2deg((zyx[0].inv() * zyx[1]).magnitude())
    np.testing.assert_allclose(attitude_error_deg(ref, act), expected, atol=1e-9)
    assert attitude_error_deg(np.zeros(3), [0.1, 0.0, 0.0]) == pytest.approx(np.rad2deg(0.1))


def test_summary_gives_the_recovery_rate_over_seeds():
    def run(seed, recovered):
        return SimpleNamespace(
            controller="backstepping", scenario="acts/recovery", seed=seed,
            flown={"fidelity": "rigid_body", "action_level": "thrust_vector",
                   "control_rate_hz": 100.0},
            metrics={"recovered": recovered, "success": recovered,
                     "failure_reason": None if recovered else "off target"})

    runs = [run(0, True), run(1, False), run(2, True), run(3, True)]
    assert recovery_rate_text(runs) == "75 %"
    lines = system_table(runs, ())
    assert "recovery rate" in lines[0] and "75 %" in lines[2]
    hover = [SimpleNamespace(**{**vars(r), "metrics": {"success": True}}) for r in runs]
    assert "recovery rate" not in system_table(hover, ())[0]


def test_backstepping_flown_from_a_harsh_start_gets_the_recovery_verdict():
    scenario = {"base": "recovery", "task": {"duration_s": 4.0}}
    res = run_episode("acts", "backstepping", scenario, 100)
    m, rec = res.metrics, res.recorder
    t, pos = np.asarray(rec.time), np.asarray(rec.position_error)
    final = t >= t[-1] - RECOVERY_HOLD_S - 1e-9
    assert m["success"] == m["recovered"]
    assert m["recovered"] == (not m["crashed"] and bool(np.all(pos[final] <= 0.05)))
    assert m["final_max_position_error_m"] == pytest.approx(np.max(pos[final]))
    # The baseline brings the load back toward its target from the harsh start.
    assert pos[-1] < pos[0]
    hover = run_episode("acts", "backstepping", {"base": "hover", "task": {
        "duration_s": 0.5}}, 0).metrics
    assert hover["recovered"] is None and hover["recovery_time_s"] is None
