"""Controllers batched over N copies: one call on (N, ...) equals N single calls."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from multilift.configs.schema import load_system_config
from multilift.controllers.acts_backstepping import ACTSBackstepping
from multilift.controllers.flycrane_robust import FlyCraneRobustController
from multilift.envs.models.acts import ACTSModel
from multilift.envs.models.flycrane import FlyCraneModel, rotation_from_euler
from multilift.envs.models.reference import Reference

pytestmark = pytest.mark.unit

ACTS_CFG = load_system_config("acts")
ACTS = ACTSModel.from_config(ACTS_CFG)
ACTS_HOME = np.concatenate(
    [ACTS_CFG.home.load_position, np.deg2rad(np.array(ACTS_CFG.home.cable_angles_deg)).ravel()]
)
FLY = FlyCraneModel.from_config(load_system_config("flycrane"))


def acts_batch(n: int, seed: int) -> tuple[dict[str, np.ndarray], Reference]:
    """N random valid ACTS states (with measurement noise) and references."""
    rng = np.random.default_rng(seed)
    X = ACTS_HOME + rng.uniform(-0.15, 0.15, (n, 9))
    X_dot = rng.uniform(-0.5, 0.5, (n, 9))
    meas = {
        "quad_pos": np.stack([ACTS.quad_positions(x) for x in X]) + rng.normal(0, 1e-3, (n, 3, 3)),
        "quad_vel": np.stack([(ACTS.jacobian_inverse(x) @ v).reshape(3, 3)
                              for x, v in zip(X, X_dot, strict=True)]),
        "load_pos": X[:, :3].copy(),
        "load_vel": X_dot[:, :3].copy(),
        "load_quat": np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)),  # an extra key, ignored
    }
    ref = Reference(np.zeros(n), X + rng.uniform(-0.1, 0.1, (n, 9)),
                    rng.normal(0, 0.3, (n, 9)), rng.normal(0, 1.0, (n, 9)))
    return meas, ref


def flycrane_batch(n: int, seed: int) -> tuple[dict[str, np.ndarray], Reference]:
    """N random valid Fly-Crane poses (unnormalised quaternions, noise) and references."""
    rng = np.random.default_rng(seed)
    spread = np.r_[np.full(3, 0.5), np.full(6, 0.4)]
    q = FLY.q_home + spread * rng.uniform(-1, 1, (n, 9))
    quats = np.stack([Rotation.from_matrix(rotation_from_euler(x[3:6])).as_quat(scalar_first=True)
                      for x in q])
    meas = {
        "quad_pos": np.stack([FLY.forward_kinematics(x) for x in q])
        + rng.normal(0, 1e-3, (n, 3, 3)),
        "load_pos": q[:, :3].copy(),
        "load_quat": quats * rng.uniform(0.5, 2.0, (n, 1)),
        "quad_vel": np.zeros((n, 3, 3)),
    }
    ref = Reference(0.0, q + rng.uniform(-0.2, 0.2, (n, 9)), rng.normal(0, 0.2, (n, 9)),
                    np.zeros((n, 9)))
    return meas, ref


CASES = {
    "acts": (lambda: ACTSBackstepping.from_config(ACTS), acts_batch),
    "flycrane": (lambda: FlyCraneRobustController.from_config(FLY), flycrane_batch),
}


def copy_of(meas: dict[str, np.ndarray], ref: Reference, e: int
            ) -> tuple[dict[str, np.ndarray], Reference]:
    time = np.asarray(ref.time)
    return ({k: v[e] for k, v in meas.items()},
            Reference(float(time[e]) if time.ndim else float(time), ref.pos[e], ref.vel[e],
                      ref.acc[e]))


@pytest.mark.parametrize("system", CASES)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_batched_equals_single_calls(system: str, seed: int) -> None:
    build, batch = CASES[system]
    ctrl = build()
    n = 17
    meas, ref = batch(n, seed)
    out = ctrl.compute(meas, ref)
    assert out.shape == (n, 3, 3)
    singles = np.stack([ctrl.compute(*copy_of(meas, ref, e)) for e in range(n)])
    assert singles.shape == (n, 3, 3)
    np.testing.assert_allclose(out, singles, rtol=0, atol=1e-12)
    # The copies differ: the test would notice a batch that repeats one copy.
    assert np.abs(np.diff(out, axis=0)).max() > 1e-3


@pytest.mark.parametrize("system", CASES)
def test_shapes_of_single_and_batched_calls(system: str) -> None:
    build, batch = CASES[system]
    ctrl = build()
    meas, ref = batch(1, 3)
    assert ctrl.compute(meas, ref).shape == (1, 3, 3)
    single = ctrl.compute(*copy_of(meas, ref, 0))
    assert single.shape == (3, 3)
    np.testing.assert_array_equal(single, ctrl.compute(meas, ref)[0])
    for n in (2, 64):
        meas, ref = batch(n, 4)
        assert ctrl.compute(meas, ref).shape == (n, 3, 3)


@pytest.mark.parametrize("system", CASES)
@pytest.mark.parametrize("field", ["load_pos", "quad_pos"])
def test_mismatched_batch_names_the_field(system: str, field: str) -> None:
    build, batch = CASES[system]
    ctrl = build()
    meas, ref = batch(4, 5)
    meas[field] = meas[field][:3]
    with pytest.raises(ValueError, match=field):
        ctrl.compute(meas, ref)


@pytest.mark.parametrize("system", CASES)
@pytest.mark.parametrize("field", ["pos", "vel"])
def test_mismatched_reference_names_the_field(system: str, field: str) -> None:
    build, batch = CASES[system]
    ctrl = build()
    meas, ref = batch(4, 6)
    parts = {"pos": ref.pos, "vel": ref.vel, "acc": ref.acc}
    parts[field] = parts[field][:3]
    with pytest.raises(ValueError, match=f"reference {field}"):
        ctrl.compute(meas, Reference(ref.time, **parts))
    parts[field] = parts[field][0]  # one copy's reference for a batch of 4
    with pytest.raises(ValueError, match=f"reference {field}"):
        ctrl.compute(meas, Reference(ref.time, **parts))


def test_acts_singular_copy_is_named() -> None:
    ctrl = ACTSBackstepping.from_config(ACTS)
    meas, ref = acts_batch(5, 7)
    meas["quad_pos"][2, 1] = meas["load_pos"][2] + [0.0, 0.0, 1.0]  # cable 2 vertical
    with pytest.raises(ValueError, match=r"copy 2: cable\(s\) \[2\] vertical"):
        ctrl.compute(meas, ref)
    coplanar = ACTS_HOME.copy()
    coplanar[4::2] = np.pi / 2  # every cable horizontal: W singular
    X = np.stack([ACTS_HOME, coplanar, ACTS_HOME])
    with pytest.raises(ValueError, match="copy 1: cables are coplanar"):
        ACTS.inverse_dynamics(X, np.zeros((3, 9)), np.zeros((3, 9)))


def test_flycrane_bad_copy_is_named() -> None:
    ctrl = FlyCraneRobustController.from_config(FLY)
    meas, ref = flycrane_batch(4, 8)
    meas["load_quat"][1] = 0.0
    with pytest.raises(ValueError, match="copy 1: load_quat"):
        ctrl.compute(meas, ref)
    meas, ref = flycrane_batch(4, 8)
    k = 2  # copy 3's quadrotor 2 on the line of its anchors
    rot = Rotation.from_quat(meas["load_quat"][3], scalar_first=True).as_matrix()
    meas["quad_pos"][3, k] = meas["load_pos"][3] + rot @ (
        0.5 * (FLY.anchors[2 * k] + FLY.anchors[2 * k + 1]))
    with pytest.raises(ValueError, match="copy 3: quadrotor 2 lies on the line"):
        ctrl.compute(meas, ref)


def test_acts_model_batched_terms_equal_single() -> None:
    rng = np.random.default_rng(9)
    X = ACTS_HOME + rng.uniform(-0.2, 0.2, (6, 9))
    X_dot, X_ddot = rng.normal(size=(6, 9)), rng.normal(size=(6, 9))
    w_e = rng.normal(size=(6, 3))
    D, G = ACTS.dynamics_terms(X, X_dot, w_e)
    f = ACTS.inverse_dynamics(X, X_dot, X_ddot, w_e)
    assert D.shape == (6, 9, 9) and G.shape == (6, 9) and f.shape == (6, 3, 3)
    for e in range(6):
        D_e, G_e = ACTS.dynamics_terms(X[e], X_dot[e], w_e[e])
        np.testing.assert_array_equal(D[e], D_e)
        np.testing.assert_array_equal(G[e], G_e)
        np.testing.assert_allclose(f[e].ravel(), D_e @ X_ddot[e] + G_e, rtol=0, atol=1e-12)
        # The compiled closed form against the numpy blocks of the paper's appendix.
        M_Q = ACTS.quad_mass_matrix
        D_np = M_Q @ ACTS.jacobian_inverse(X[e]) + ACTS.tension_acceleration_matrix(X[e])
        G_np = M_Q @ (ACTS.c(X[e], X_dot[e]) - np.tile(ACTS.g_vec, 3)) - (
            ACTS.tension_gravity_term(X[e], w_e[e]))
        np.testing.assert_allclose(D_e, D_np, rtol=0, atol=1e-12)
        np.testing.assert_allclose(G_e, G_np, rtol=0, atol=1e-12)


def test_flycrane_model_batched_equals_single() -> None:
    meas, _ = flycrane_batch(5, 10)
    rot = np.stack([Rotation.from_quat(x, scalar_first=True).as_matrix()
                    for x in meas["load_quat"]])
    q = FLY.configuration_from_poses(meas["quad_pos"], meas["load_pos"], rot)
    jac = FLY.jacobian(q)
    assert q.shape == (5, 9) and jac.shape == (5, 9, 9)
    for e in range(5):
        q_e = FLY.configuration_from_poses(meas["quad_pos"][e], meas["load_pos"][e], rot[e])
        np.testing.assert_allclose(q[e], q_e, rtol=0, atol=1e-12)
        np.testing.assert_allclose(jac[e], FLY.jacobian(q_e), rtol=0, atol=1e-12)
