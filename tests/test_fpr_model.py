"""FPR model (paper's eq. 9) against finite differences and MuJoCo's tree of the same robot.

The reference is MuJoCo's own dynamics of the robot built by ``fpr_builder``: its joint
space mass matrix (``qM``, ``d.M`` in MuJoCo 4, through ``mj_fullM``) and bias
``qfrc_bias`` (C nu + g), read on the rows and columns of the platform's free joint and
the three hinges (the model's nu).
The model reduces each quadrotor to a point mass at its leg's end. MuJoCo's quadrotors
are rigid bodies on ball joints, and their rotational inertia enters the hinge and
platform rows through the leg's rotation. So the test robot gives the quadrotors an
inertia of 1e-10 kg m^2 (the mass stays 1.05 kg): what it adds to the reduced block is
below 1e-10 * |J_w|^2 ~ 1e-10 and to the bias below 1e-10 * |omega|^2 ~ 1e-8 for the
rates drawn here (|omega| < ~10 rad/s), well under the 1e-7 tolerance used; the rest of
the two computations agree to rounding (~1e-13). A second test keeps the real inertia and
checks that the difference is exactly the quadrotors' rotational term, so the reduction
drops that and nothing else.
"""

from __future__ import annotations

import ast
from pathlib import Path

import mujoco
import numpy as np
import pytest
from pydantic import ValidationError

import multilift
from multilift.configs.fpr_schema import FprConfig, FprLegConfig, FprPlatformConfig
from multilift.configs.schema import QuadrotorConfig
from multilift.envs.models.fpr import NQ, NV, FprModel
from multilift.envs.sim.fpr_builder import FprNames, build_fpr_model, home_qpos, reduced_indices

pytestmark = pytest.mark.unit

CFG = FprConfig()
#: The same robot with point-mass quadrotors (see the module docstring).
CFG_POINT = FprConfig(quadrotor=QuadrotorConfig(inertia=(1e-10, 1e-10, 1e-10)))
NAMES = FprNames()
SEEDS = range(12)
TOL = 1e-7


def _random_state(model: mujoco.MjModel, rng: np.random.Generator
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Random full qpos/qvel: any platform pose, legs over -60..150 deg, random balls."""
    qpos = model.qpos0.copy()
    qvel = np.zeros(model.nv)
    qi, vi = reduced_indices(model)
    qpos[qi[:3]] = rng.uniform(-2, 2, 3)
    quat = rng.normal(size=4)
    qpos[qi[3:7]] = quat / np.linalg.norm(quat)
    qpos[qi[7:]] = rng.uniform(np.deg2rad(-60), np.deg2rad(150), 3)
    for i in range(3):
        adr = model.joint(NAMES.ball(i)).qposadr[0]
        ball = rng.normal(size=4)
        qpos[adr:adr + 4] = ball / np.linalg.norm(ball)
    qvel[vi] = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-4, 4, 3),
                               rng.uniform(-3, 3, 3)])
    return qpos, qvel


def _mujoco_terms(model: mujoco.MjModel, qpos: np.ndarray, qvel: np.ndarray
                  ) -> tuple[mujoco.MjData, np.ndarray, np.ndarray]:
    """(data, reduced qM (9, 9), reduced qfrc_bias (9,)) at a state."""
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = qpos, qvel
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)  # MuJoCo 4: reads its sparse inertia (d.M)
    _, vi = reduced_indices(model)
    return data, full[np.ix_(vi, vi)], data.qfrc_bias[vi].copy()


def _integrate(model: mujoco.MjModel, qpos: np.ndarray, qvel: np.ndarray, h: float
               ) -> np.ndarray:
    """qpos moved by qvel for h seconds on the manifold (MuJoCo's own quaternion update)."""
    out = qpos.copy()
    mujoco.mj_integratePos(model, out, qvel, h)
    return out


@pytest.fixture(scope="module")
def robot() -> tuple[mujoco.MjModel, FprModel]:
    return build_fpr_model(CFG_POINT), FprModel.from_config(CFG_POINT)


# --- config -----------------------------------------------------------------------------


def test_config_defaults_and_validation():
    assert CFG.quadrotor.mass == 1.05 and CFG.quadrotor.inertia == (0.010, 0.010, 0.018)
    assert CFG.attachment_azimuths_deg == (0.0, 120.0, 240.0)
    with pytest.raises(ValidationError):
        FprLegConfig(angle_min_deg=40.0, angle_max_deg=30.0)
    with pytest.raises(ValidationError):
        FprLegConfig(home_angle_deg=90.0)
    with pytest.raises(ValidationError):
        FprPlatformConfig(inertia=(1.0, 1.0, 3.0))  # violates the triangle inequality
    with pytest.raises(ValidationError):
        FprConfig(legs=3)  # unknown key
    with pytest.raises(ValidationError):
        FprPlatformConfig(mass="0.3")  # a string is no number


def test_fpr_schema_is_a_leaf():
    """``configs/fpr_schema.py`` imports nothing of the package but the config layer."""
    path = Path(multilift.__file__).parent / "configs" / "fpr_schema.py"
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            found.add("." * node.level + (node.module or ""))
    ours = {name for name in found if name.startswith(("multilift", "."))}
    assert ours and all(name.startswith("multilift.configs.") for name in ours), ours
    assert "multilift.configs.schema" in ours  # the shared quadrotor and physics blocks


# --- builder and kinematics -------------------------------------------------------------


def test_builder_tree_and_home():
    model = build_fpr_model(CFG)
    assert model.neq == 0  # a tree: no loop constraints
    assert (model.nq, model.nv) == (7 + 3 * (1 + 4), 6 + 3 * (1 + 3))
    assert model.joint(NAMES.root).type[0] == mujoco.mjtJoint.mjJNT_FREE
    for i in range(3):
        assert model.joint(NAMES.hinge(i)).type[0] == mujoco.mjtJoint.mjJNT_HINGE
        assert model.joint(NAMES.ball(i)).type[0] == mujoco.mjtJoint.mjJNT_BALL
        np.testing.assert_allclose(model.joint(NAMES.hinge(i)).range,
                                   np.deg2rad([CFG.leg.angle_min_deg, CFG.leg.angle_max_deg]))
    total = CFG.platform.mass + 3 * (CFG.leg.mass + CFG.quadrotor.mass)
    assert mujoco.mj_getTotalmass(model) == pytest.approx(total)
    data = mujoco.MjData(model)
    data.qpos[:] = home_qpos(model, CFG)
    mujoco.mj_forward(model, data)
    fpr = FprModel.from_config(CFG)
    qi, _ = reduced_indices(model)
    x = fpr.quadrotor_positions(data.qpos[qi])
    # Level quadrotors at 45 deg elevation, 120 deg apart, 0.99 m from one another.
    el = np.deg2rad(CFG.leg.home_angle_deg)
    assert x[:, 2] == pytest.approx(CFG.home_position[2] + CFG.leg.length * np.sin(el))
    assert np.linalg.norm(x[0] - x[1]) == pytest.approx(
        np.sqrt(3) * (CFG.platform.radius + CFG.leg.length * np.cos(el)))
    for i in range(3):
        np.testing.assert_allclose(data.body(NAMES.quad(i)).xquat, [1, 0, 0, 0], atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_positions_and_jacobian(robot, seed):
    """Quadrotor positions match MuJoCo's; J nu matches central differences of them (error
    O(h^2) ~ 1e-12 plus rounding 1e-16 / h ~ 1e-10) and MuJoCo's ``mj_jacBody``."""
    model, fpr = robot
    qpos, qvel = _random_state(model, np.random.default_rng(seed))
    qi, vi = reduced_indices(model)
    data, _, _ = _mujoco_terms(model, qpos, qvel)
    x = fpr.quadrotor_positions(qpos[qi])
    for i in range(3):
        np.testing.assert_allclose(x[i], data.body(NAMES.quad(i)).xpos, atol=1e-12)
    h = 1e-6
    fd = (fpr.quadrotor_positions(_integrate(model, qpos, qvel, h)[qi])
          - fpr.quadrotor_positions(_integrate(model, qpos, qvel, -h)[qi])) / (2 * h)
    jac = fpr.jacobian(qpos[qi])
    assert jac.shape == (9, NV)
    np.testing.assert_allclose(jac @ qvel[vi], fd.ravel(), atol=1e-7)
    for i in range(3):
        jacp = np.zeros((3, model.nv))
        mujoco.mj_jacBody(model, data, jacp, None, model.body(NAMES.quad(i)).id)
        np.testing.assert_allclose(jac[3 * i:3 * i + 3], jacp[:, vi], atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_actuation_is_mujoco_force_at_quadrotors(robot, seed):
    """tau = J^T f equals the generalized force MuJoCo makes of the thrusts at the centres."""
    model, fpr = robot
    rng = np.random.default_rng(100 + seed)
    qpos, qvel = _random_state(model, rng)
    qi, vi = reduced_indices(model)
    data, _, _ = _mujoco_terms(model, qpos, qvel)
    f = rng.uniform(-15, 15, (3, 3))
    qfrc = np.zeros(model.nv)
    for i in range(3):
        body = model.body(NAMES.quad(i)).id
        mujoco.mj_applyFT(model, data, f[i], np.zeros(3), data.xpos[body], body, qfrc)
    np.testing.assert_allclose(fpr.actuation(qpos[qi], f), qfrc[vi], atol=1e-10)


# --- dynamics, eq. 9 --------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_mass_matrix_coriolis_and_gravity_match_mujoco(robot, seed):
    model, fpr = robot
    qpos, qvel = _random_state(model, np.random.default_rng(200 + seed))
    qi, vi = reduced_indices(model)
    q, nu = qpos[qi], qvel[vi]
    assert q.shape == (NQ,)
    # Only the reduced robot moves: the ball rates are 0, as the reduction assumes.
    _, mass_mj, bias_mj = _mujoco_terms(model, qpos, qvel)
    _, _, grav_mj = _mujoco_terms(model, qpos, np.zeros(model.nv))
    mass = fpr.mass_matrix(q)
    np.testing.assert_allclose(mass, mass.T, atol=1e-14)
    assert np.linalg.eigvalsh(mass).min() > 0
    np.testing.assert_allclose(mass, mass_mj, rtol=0, atol=TOL)
    np.testing.assert_allclose(fpr.gravity_vector(q), grav_mj, rtol=0, atol=TOL)
    c_nu = fpr.coriolis(q, nu) @ nu
    assert np.abs(c_nu).max() > 1.0  # a real velocity term, not a vanishing one
    np.testing.assert_allclose(c_nu, bias_mj - grav_mj, rtol=0, atol=TOL)
    np.testing.assert_allclose(fpr.bias(q, nu), bias_mj, rtol=0, atol=TOL)


@pytest.mark.parametrize("seed", SEEDS[:4])
def test_reduction_drops_exactly_the_quadrotor_rotation(seed):
    """With the quadrotors' real inertia, MuJoCo's reduced block exceeds the model's M by
    sum J_w^T I_w J_w of the quadrotor bodies (J_w their angular Jacobian on nu): the
    point-mass reduction drops their rotational inertia and nothing else."""
    model, fpr = build_fpr_model(CFG), FprModel.from_config(CFG)
    qpos, qvel = _random_state(model, np.random.default_rng(300 + seed))
    qi, vi = reduced_indices(model)
    data, mass_mj, _ = _mujoco_terms(model, qpos, qvel)
    rot_term = np.zeros((NV, NV))
    for i in range(3):
        body = model.body(NAMES.quad(i)).id
        jacr = np.zeros((3, model.nv))
        mujoco.mj_jacBody(model, data, None, jacr, body)
        rot = data.xmat[body].reshape(3, 3)
        inertia = rot @ np.diag(CFG.quadrotor.inertia) @ rot.T
        rot_term += jacr[:, vi].T @ inertia @ jacr[:, vi]
    assert np.abs(rot_term).max() > 1e-3  # the dropped term is not negligible here
    np.testing.assert_allclose(fpr.mass_matrix(qpos[qi]) + rot_term, mass_mj, atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_mdot_minus_2c_is_skew_symmetric(robot, seed):
    """M_dot (central differences along nu, h = 1e-6: error ~1e-10) minus 2 C is skew."""
    model, fpr = robot
    qpos, qvel = _random_state(model, np.random.default_rng(400 + seed))
    qi, vi = reduced_indices(model)
    q, nu = qpos[qi], qvel[vi]
    h = 1e-6
    mdot = (fpr.mass_matrix(_integrate(model, qpos, qvel, h)[qi])
            - fpr.mass_matrix(_integrate(model, qpos, qvel, -h)[qi])) / (2 * h)
    cor = fpr.coriolis(q, nu)
    assert np.abs(mdot).max() > 0.1 and np.abs(cor).max() > 0.1
    n = mdot - 2 * cor
    np.testing.assert_allclose(n + n.T, 0.0, atol=1e-7)
    # The check can fail: dropping the gyroscopic part of C breaks it.
    wrong = cor.copy()
    wrong[3:6, 3:6] -= 0.5 * (cor[3:6, 3:6] + cor[3:6, 3:6].T) + np.eye(3)
    assert np.abs((mdot - 2 * wrong) + (mdot - 2 * wrong).T).max() > 1e-3


def test_acceleration_solves_eq9(robot):
    """nu_dot from eq. 9 under hover thrusts: M nu_dot + C nu + g = J^T f holds."""
    model, fpr = robot
    qpos, qvel = _random_state(model, np.random.default_rng(7))
    qi, vi = reduced_indices(model)
    q, nu = qpos[qi], qvel[vi]
    f = np.tile([0.0, 0.0, 9.81 * 1.2], (3, 1))
    tau = fpr.actuation(q, f)
    acc = fpr.acceleration(q, nu, tau)
    np.testing.assert_allclose(fpr.mass_matrix(q) @ acc + fpr.bias(q, nu), tau, atol=1e-10)
    with pytest.raises(ValueError):
        fpr.mass_matrix(q[:9])


def test_dynamics_terms_equal_the_separate_terms() -> None:
    fpr = FprModel.from_config(CFG)
    rng = np.random.default_rng(4)
    q = np.concatenate([rng.uniform(-1, 1, 3), [1.0, 0.0, 0.0, 0.0], rng.uniform(0.2, 1.2, 3)])
    q[3:7] = rng.normal(size=4)
    q[3:7] /= np.linalg.norm(q[3:7])
    nu = rng.uniform(-2, 2, NV)
    mass, cor, grav, jac = fpr.dynamics_terms(q, nu)
    np.testing.assert_allclose(jac, fpr.jacobian(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(mass, fpr.mass_matrix(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(cor, fpr.coriolis(q, nu), rtol=0, atol=1e-12)
    np.testing.assert_allclose(grav, fpr.gravity_vector(q), rtol=0, atol=1e-12)
