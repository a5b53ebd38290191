"""The simulator against the statics of the paper and against Newton: cables, thrust, yaw.

- A static hover (the model's static thrusts commanded, and the backstepping controller)
  gives the model's static tensions (2%) and a thrust sum equal to the total weight (1%).
- The reset starts every cable's limit in force: the first physics step carries the
  static tensions (1%) and the load does not drop.
- A cable pulls and never pushes; it goes slack when its quadrotor falls toward the load,
  and a load whose cables are all slack falls at g.
- The model's W and t_bar match hand-computed cases and finite differences.
- The onboard loop of a rigid quadrotor turns a yaw error back to zero (and a mixer with
  the drag-torque sign flipped would make it diverge: the test logic sees that).
- No MuJoCo warning under noisy random controls (Menagerie's model test).
"""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import multilift  # noqa: F401  (registers the ids)
from multilift.configs.schema import load_system_config
from multilift.envs.core.env_episode import trim_quaternion
from multilift.envs.flight.rotors import mixer_matrix
from multilift.envs.models.acts import ACTSModel
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.rotations import quats_to_rots
from multilift.envs.sim.simulation import CableSimulation

pytestmark = pytest.mark.integration

CFG = load_system_config("acts")
MODEL = CableSystemModel.from_config(CFG)
G = CFG.physics.gravity
TOTAL_WEIGHT = (CFG.n_quadrotors * CFG.quadrotor.mass + CFG.load.mass) * G
IDENTITY_QUAT = np.array([1.0, 0.0, 0.0, 0.0])
FIDELITIES = ["rigid_body", "ideal_thrust"]


def home_positions() -> tuple[np.ndarray, np.ndarray]:
    x = np.concatenate(
        [CFG.home.load_position, np.deg2rad(np.array(CFG.home.cable_angles_deg)).ravel()]
    )
    return ACTSModel.from_config(CFG).quad_positions(x), np.array(CFG.home.load_position)


def static_hover() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Home positions, cable directions, static tensions and static thrust vectors."""
    quad_pos, load_pos = home_positions()
    u = MODEL.cable_directions(quad_pos, load_pos)
    tensions = MODEL.static_tensions(u)
    return quad_pos, load_pos, tensions, MODEL.thrust_vectors(tensions, u)


def make_sim(fidelity: str, level: str = "thrust_vector", **reset) -> CableSimulation:
    quad_pos, load_pos, _, thrust = static_hover()
    sim = CableSimulation(
        CFG, quad_pos, load_pos, IDENTITY_QUAT, fidelity=fidelity, action_level=level
    )
    quats = np.stack([trim_quaternion(f) for f in thrust])
    reset.setdefault("quad_quats", quats)
    sim.reset(quad_pos, load_pos, IDENTITY_QUAT, **reset)
    return sim


def yaw_of(quat: np.ndarray) -> float:
    w, x, y, z = quat
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


# ---------------------------------------------------------------------------- statics
@pytest.mark.parametrize("fidelity", FIDELITIES)
def test_static_hover_tensions_and_thrust_match_the_model(fidelity: str) -> None:
    quad_pos, load_pos, tensions, thrust = static_hover()
    sim = make_sim(fidelity)
    for _ in range(100):  # 1 s
        sim.step(thrust)
    state = sim.physical_state()
    np.testing.assert_allclose(state["cable_tension"], tensions, rtol=0.02)
    assert state["thrust"][:, 2].sum() == pytest.approx(TOTAL_WEIGHT, rel=0.01)
    np.testing.assert_allclose(state["thrust"], thrust, atol=0.01 * CFG.quadrotor.max_thrust)
    # The team stays where it was put (open loop, so this holds only at the equilibrium).
    np.testing.assert_allclose(state["load_pos"], load_pos, atol=1e-3)
    np.testing.assert_allclose(state["quad_pos"], quad_pos, atol=1e-3)


@pytest.mark.parametrize(("system", "fidelity", "rate_hz"), [
    ("acts", "rigid_body", 600.0), ("acts", "ideal_thrust", 600.0),
    ("flycrane", "rigid_body", 600.0), ("flycrane", "ideal_thrust", 100.0)])
def test_the_first_physics_step_carries_the_static_tensions(system, fidelity, rate_hz):
    """The reset puts every cable's limit in force at its static tension: the reset's
    reading and the first period's (at 600 Hz: the first physics step) are the model's
    closed-form statics within 1 % (measured within 2e-7), and the load does not drop
    (measured < 0.1 um; before, the first step carried 0 N, the second +77 %, and the load
    dropped 18-34 um). Levels with the observer's trim (zero action holds the start)."""
    env_id = {"acts": "multilift/ACTS-v1", "flycrane": "multilift/FlyCrane-v1"}[system]
    level = {"acts": "acceleration", "flycrane": "velocity"}[system]
    env = gym.make(env_id, fidelity=fidelity, action_level=level, control_rate_hz=rate_hz,
                   compute_capacity_margin=False)
    u = env.unwrapped
    _, info = env.reset(seed=0)  # a perturbed start, held by its own static thrusts
    state = u.physical_state()
    rot = quats_to_rots(state["load_quat"])
    static = u.truth.static_tensions(
        u.truth.cable_directions(state["quad_pos"], state["load_pos"], rot), rot)
    assert np.all(static > 0.1)
    np.testing.assert_allclose(info["cable_tension"], static, rtol=0.01)
    info = env.step(np.zeros(env.action_space.shape, np.float32))[4]
    np.testing.assert_allclose(info["cable_tension"], static, rtol=0.01)
    drop = state["load_pos"][2] - u.physical_state()["load_pos"][2]
    print(f"{system} {fidelity} {rate_hz} Hz: tension error "
          f"{np.abs(info['cable_tension'] / static - 1).max():.1e}, drop {drop * 1e6:.3f} um")
    assert drop < 1e-6


@pytest.mark.parametrize("fidelity", FIDELITIES)
def test_backstepping_hover_carries_the_weight(fidelity: str) -> None:
    from multilift.controllers.acts_backstepping import ACTSBackstepping

    env = gym.make("multilift/ACTS-v1", fidelity=fidelity, compute_capacity_margin=False)
    u = env.unwrapped
    ctrl = ACTSBackstepping.from_config(u.nominal_model)
    env.reset(seed=0)
    thrust_sums, tension_errors = [], []
    for k in range(300):  # 3 s; average the last second
        action = u.action_map.to_normalized(ctrl.compute(u.measurement(), u.reference()))
        _, _, terminated, truncated, info = env.step(action)
        assert not (terminated or truncated)
        if k >= 200:
            state = u.physical_state()
            dirs = u.truth.cable_directions(state["quad_pos"], state["load_pos"])
            expected = u.truth.static_tensions(dirs)
            thrust_sums.append(info["thrust"][:, 2].sum())
            tension_errors.append(np.max(np.abs(info["cable_tension"] / expected - 1.0)))
    assert np.mean(thrust_sums) == pytest.approx(TOTAL_WEIGHT, rel=0.01)
    assert max(tension_errors) < 0.02


# ---------------------------------------------------------------------------- cables
def test_cable_never_pushes_under_random_actions() -> None:
    env = gym.make("multilift/ACTS-v1", compute_capacity_margin=False)
    u = env.unwrapped
    sim, model, data = u.sim, u.model, u.data
    env.reset(seed=0)
    load_dofs = slice(sim._load_vadr, sim._load_vadr + 3)
    rng = np.random.default_rng(0)
    hover = np.array([0.0, 0.0, 2 * 12.4 / CFG.quadrotor.max_thrust - 1.0] * 3)
    checked = slack_seen = 0
    for _ in range(300):
        action = np.clip(hover + rng.uniform(-0.4, 0.4, 9), -1, 1)
        _, _, terminated, truncated, _ = env.step(action)
        raw = data.sensordata[sim.layout.tension_adr]
        assert np.all(raw >= 0.0)
        state = u.physical_state()
        lengths = np.array([data.tendon(f"cable{j}").length[0] for j in range(MODEL.m)])
        slack = lengths < MODEL.lengths - 1e-4
        assert np.all(state["cable_tension"][slack] == 0.0)
        slack_seen += int(slack.any())
        if not any(model.geom_bodyid[g] == sim._load_body for g in data.contact.geom.ravel()):
            # The only other force on the load is its cables: sum_j t_j u_j, t_j >= 0, with
            # u_j from the load to the quadrotor (a pull). A push would flip the sign.
            dirs = MODEL.cable_directions(state["quad_pos"], state["load_pos"])
            np.testing.assert_allclose(
                data.qfrc_constraint[load_dofs], dirs.T @ state["cable_tension"], atol=0.05
            )
            checked += 1
        if terminated or truncated:
            env.reset(seed=int(rng.integers(1000)))
    assert checked > 100
    assert slack_seen > 0  # the rollout exercised slack cables too


@pytest.mark.parametrize("fidelity", FIDELITIES)
def test_cable_goes_slack_when_its_quadrotor_falls_toward_the_load(fidelity: str) -> None:
    _, _, tensions, thrust = static_hover()
    sim = make_sim(fidelity)
    command = thrust.copy()
    command[0] = [0.0, 0.0, 0.2 * CFG.quadrotor.mass * G]  # well below its weight
    for _ in range(10):
        sim.step(command)
        t = sim.physical_state()["cable_tension"]
        assert t[0] == 0.0
        assert np.all(t[1:] > 0.5 * tensions[1:])  # the others still hold the load
    assert sim.data.tendon("cable0").length[0] < MODEL.lengths[0] - 1e-3


@pytest.mark.parametrize("fidelity", FIDELITIES)
def test_load_falls_freely_when_all_cables_are_slack(fidelity: str) -> None:
    quad_pos, load_pos, _, _ = static_hover()
    toward_load = -MODEL.cable_directions(quad_pos, load_pos)
    sim = make_sim(fidelity, quad_velocities=0.5 * toward_load)
    prev = sim.physical_state()
    accelerations = []
    for _ in range(20):
        sim.step(np.zeros((MODEL.n, 3)))  # no thrust: everyone falls, quadrotors first
        state = sim.physical_state()
        assert np.all(state["cable_tension"] == 0.0)
        accelerations.append((state["load_vel"] - prev["load_vel"]) / sim.dt)
        prev = state
    acc = np.array(accelerations)
    np.testing.assert_allclose(acc[:, 2], -G, rtol=0.05)
    np.testing.assert_allclose(acc[:, :2], 0.0, atol=0.05 * G)


# ---------------------------------------------------------------------------- model
def symmetric_directions(theta: float, phis=(0.0, 2 * np.pi / 3, 4 * np.pi / 3)) -> np.ndarray:
    return np.array(
        [[np.sin(theta) * np.cos(p), np.sin(theta) * np.sin(p), np.cos(theta)] for p in phis]
    )


@pytest.mark.unit
@pytest.mark.parametrize("theta_deg", [20.0, 40.0, 60.0])
def test_wrench_matrix_and_static_tensions_symmetric_case(theta_deg: float) -> None:
    theta = np.deg2rad(theta_deg)
    u = symmetric_directions(theta)
    W = MODEL.wrench_matrix(u)
    # By hand: column j is u_j; the vertical row is cos(theta) everywhere.
    np.testing.assert_allclose(W[:, 0], [np.sin(theta), 0.0, np.cos(theta)], atol=1e-15)
    np.testing.assert_allclose(W[2], np.cos(theta))
    # Symmetric team: each cable carries a third of the load's weight along the vertical.
    t = MODEL.static_tensions(u)
    np.testing.assert_allclose(t, CFG.load.mass * G / (3 * np.cos(theta)), rtol=1e-12)
    np.testing.assert_allclose(W @ t, [0.0, 0.0, CFG.load.mass * G], atol=1e-12)


@pytest.mark.unit
@pytest.mark.parametrize("theta_deg", [0.0, 35.0, 40.0, 60.0])
def test_max_tension_closed_form(theta_deg: float) -> None:
    theta = np.deg2rad(theta_deg)
    u = symmetric_directions(theta)
    m, fbar = CFG.quadrotor.mass, CFG.quadrotor.max_thrust
    expected = -m * G * np.cos(theta) + np.sqrt(fbar**2 - m**2 * G**2 * np.sin(theta) ** 2)
    t_bar = MODEL.max_tensions(u)
    np.testing.assert_allclose(t_bar, expected, rtol=1e-12)
    if theta_deg == 0.0:
        np.testing.assert_allclose(t_bar, fbar - m * G, rtol=1e-12)
    # The bound is where the quadrotor's thrust reaches f_bar (Newton: f = t u - m g).
    thrust = MODEL.thrust_vectors(t_bar, u)
    np.testing.assert_allclose(np.linalg.norm(thrust, axis=1), fbar, rtol=1e-12)


@pytest.mark.unit
def test_max_tension_is_nan_where_the_quadrotor_cannot_hold_itself() -> None:
    weak = CableSystemModel(**{**MODEL.__dict__, "max_thrust": np.full(3, 8.0)})
    u = symmetric_directions(np.deg2rad(80.0))  # f_bar = 8 N < m g sin(80 deg) = 10.1 N
    assert np.all(np.isnan(weak.max_tensions(u)))


@pytest.mark.unit
def test_wrench_matrix_rigid_load_moment_rows() -> None:
    anchors = np.array(
        [
            [0.1, 0.0, 0.0],
            [-0.1, 0.0, 0.0],
            [0.0, 0.1, 0.0],
            [0.0, -0.1, 0.0],
            [0.1, 0.1, 0.0],
            [-0.1, -0.1, 0.0],
        ]
    )
    rigid = CableSystemModel(
        n=3,
        m=6,
        d=6,
        quad_mass=np.full(3, 1.0),
        max_thrust=np.full(3, 18.0),
        min_thrust=np.zeros(3),
        cable_quad=np.array([0, 0, 1, 1, 2, 2]),
        anchors=anchors,
        lengths=np.ones(6),
        load_mass=1.0,
        load_inertia=np.full(3, 0.01),
        gravity=G,
    )
    up = np.tile([0.0, 0.0, 1.0], (6, 1))
    W = rigid.wrench_matrix(up)
    # b x e_z = (b_y, -b_x, 0) by hand.
    np.testing.assert_allclose(
        W[3:].T, np.stack([anchors[:, 1], -anchors[:, 0], np.zeros(6)], axis=1), atol=1e-15
    )
    # A rotated load rotates the anchors: 90 deg about z maps (0.1, 0, 0) to (0, 0.1, 0).
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(rigid.wrench_matrix(up, rot)[3:, 0], [0.1, 0.0, 0.0], atol=1e-15)


@pytest.mark.unit
def test_cable_force_derivative_matches_finite_differences() -> None:
    quad_pos, load_pos, tensions, _ = static_hover()
    rng = np.random.default_rng(3)
    quad_pos = quad_pos + rng.uniform(-0.05, 0.05, quad_pos.shape)
    t = tensions * rng.uniform(0.8, 1.2, tensions.shape)

    def cable_force(qp: np.ndarray, lp: np.ndarray) -> np.ndarray:
        return MODEL.wrench_matrix(MODEL.cable_directions(qp, lp)) @ t

    vec = MODEL.cable_vectors(quad_pos, load_pos)
    length = np.linalg.norm(vec, axis=1)
    u = vec / length[:, None]
    h = 1e-6
    for i in range(MODEL.n):
        # d(W t)/d(q_i) = t_i (I - u_i u_i^T) / |q_i - p| by hand (one cable per quadrotor).
        analytic = t[i] * (np.eye(3) - np.outer(u[i], u[i])) / length[i]
        numeric = np.empty((3, 3))
        for a in range(3):
            dq = np.zeros_like(quad_pos)
            dq[i, a] = h
            numeric[:, a] = (
                cable_force(quad_pos + dq, load_pos) - cable_force(quad_pos - dq, load_pos)
            ) / (2 * h)
        np.testing.assert_allclose(numeric, analytic, atol=1e-6)
    numeric_load = np.stack(
        [
            (cable_force(quad_pos, load_pos + h * e) - cable_force(quad_pos, load_pos - h * e))
            / (2 * h)
            for e in np.eye(3)
        ],
        axis=1,
    )
    analytic_load = -sum(
        t[i] * (np.eye(3) - np.outer(u[i], u[i])) / length[i] for i in range(MODEL.n)
    )
    np.testing.assert_allclose(numeric_load, analytic_load, atol=1e-6)


# ---------------------------------------------------------------------------- attitude
def yaw_run(flip_drag_sign: bool, seconds: float = 1.0, yaw0: float = 0.3) -> np.ndarray:
    """Yaw of quadrotor 0 every control step, started at ``yaw0`` under a hover command."""
    _, _, _, thrust = static_hover()
    quats = np.stack([trim_quaternion(f) for f in thrust])
    # Quadrotor 0's trim is a pure tilt about y (its thrust has no y part): add yaw on top.
    turn = np.array([np.cos(yaw0 / 2), 0.0, 0.0, np.sin(yaw0 / 2)])
    mujoco.mju_mulQuat(quats[0], quats[0].copy(), turn)
    sim = make_sim("rigid_body", quad_quats=quats)
    if flip_drag_sign:
        mixer = mixer_matrix(CFG.quadrotor)
        mixer[3] *= -1.0  # an allocation that believes the rotors spin the other way
        sim._mixer_inv = np.linalg.inv(mixer)
    yaws = [yaw_of(sim.physical_state()["quad_quat"][0])]
    for _ in range(round(seconds / sim.dt)):
        sim.step(thrust)
        yaws.append(yaw_of(sim.physical_state()["quad_quat"][0]))
    return np.array(yaws)


def test_onboard_loop_turns_yaw_back_to_zero() -> None:
    yaws = yaw_run(flip_drag_sign=False)
    assert yaws[0] == pytest.approx(0.3, abs=0.01)
    # Right direction from the start (the rotor drag torque opposes the error) ...
    assert yaws[10] < yaws[0] - 0.01
    # ... at the rate the rotor limits allow (the yaw torque saturates: about 4 rad/s^2):
    # through zero within 0.5 s, overshoot under half the error, settled after 1 s.
    assert np.min(yaws[:51]) < 0.0
    assert np.min(yaws) > -0.5 * yaws[0]
    assert abs(yaws[-1]) < 0.01
    assert np.max(yaws) <= yaws[0] + 1e-6


def test_flipped_drag_sign_would_be_caught() -> None:
    # The negative control for the test above: the same logic on a wrong mixer fails.
    yaws = yaw_run(flip_drag_sign=True, seconds=0.5)
    assert yaws[10] > yaws[0]
    assert abs(yaws[-1]) > 2 * abs(yaws[0])


def test_yaw_correction_keeps_the_team_aloft() -> None:
    # Yaw has the lowest priority in the onboard mixer: turning back costs no thrust.
    _, load_pos, tensions, thrust = static_hover()
    quats = np.stack([trim_quaternion(f) for f in thrust])
    mujoco.mju_mulQuat(quats[0], quats[0].copy(), np.array([np.cos(0.15), 0, 0, np.sin(0.15)]))
    sim = make_sim("rigid_body", quad_quats=quats)
    for _ in range(100):
        sim.step(thrust)
        state = sim.physical_state()
        assert state["thrust"][:, 2].sum() == pytest.approx(TOTAL_WEIGHT, rel=0.01)
    np.testing.assert_allclose(state["load_pos"], load_pos, atol=0.01)
    np.testing.assert_allclose(state["cable_tension"], tensions, rtol=0.02)


# ---------------------------------------------------------------------------- warnings
@pytest.mark.parametrize(
    ("fidelity", "level"),
    [
        ("rigid_body", "thrust_vector"),
        ("rigid_body", "rotor"),
        ("rigid_body", "velocity"),
        ("ideal_thrust", "thrust_vector"),
        ("ideal_thrust", "acceleration"),
    ],
)
def test_no_mujoco_warnings_under_noisy_controls(fidelity: str, level: str) -> None:
    env = gym.make(
        "multilift/ACTS-v1", fidelity=fidelity, action_level=level, compute_capacity_margin=False
    )
    u = env.unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(round(2.0 / u.dt)):  # 2 s through the crash: contacts included
        u.sim.step(u.action_map.to_physical(rng.uniform(-1, 1, u.action_space.shape)))
    warnings = {
        mujoco.mjtWarning(i).name: w.number for i, w in enumerate(u.data.warning) if w.number
    }
    assert not warnings
    assert np.all(np.isfinite(u.data.qpos)) and np.all(np.isfinite(u.data.qvel))


@pytest.mark.integration
def test_motor_lag_is_first_order() -> None:
    """With motor_time_constant = tau, rotor thrust follows its command as 1 - e^(-t/tau)."""
    import gymnasium as gym

    tau = 0.02
    env = gym.make("multilift/ACTS-v1", config={"quadrotor": {"motor_time_constant": tau}},
                   action_level="rotor").unwrapped
    env.reset(seed=0)
    sim = env.sim
    # Episodes start with the rotors at their trim thrust: the team does not drop.
    weight = 9.81 * (3 * env.config.quadrotor.mass + env.config.load.mass)
    assert sim.data.act.sum() == pytest.approx(weight, rel=0.05)
    sim.reset()  # now at rest
    start = sim.data.actuator_force[:4].copy()
    target = np.full((3, 4), 3.5)
    sim.step(target)  # one control period: 6 substeps of 1/600 s at 100 Hz
    t = sim.n_substeps * sim.timestep
    expected = 3.5 * (1.0 - np.exp(-t / tau))
    force = sim.data.actuator_force[:4]
    assert np.allclose(start, 0.0)
    # actuator_force is the filter state at the start of the last substep.
    t_prev = t - sim.timestep
    assert np.allclose(force, 3.5 * (1.0 - np.exp(-t_prev / tau)), rtol=0.02)
    assert np.all(force < expected)
