"""The compiled wrench code: exact against independent references, and in the env step.

The numpy API (``capacity_margin``, ``square_margin``, ``system_capacity_margin``) and the
env's compiled step call the same numba functions; these tests check them against
references written here (hyperplane shifting from SVD null spaces, scipy's bounded least
squares, cvxpy's SOCP), and check the step's gamma, observation and reward options.
"""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest
from scipy.optimize import lsq_linear
from wrench_cases import AZ, acts_model, coupled_space_3d, flycrane_like, random_case

import multilift  # noqa: F401
from multilift.envs.core import kernel_layout as kl
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.rotations import quats_to_rots
from multilift.envs.models.wrench import (
    TensionSpace,
    capacity_margin,
    square_margin,
    support_margin,
    system_capacity_margin,
)
from multilift.envs.models.wrench.socp import cvxpy_set_distance
from multilift.envs.models.wrench.system import pack_model, packed_margin
from multilift.envs.models.wrench.zonotope import box_distance

LONG_HOVER = {"base": "hover", "task": {"kind": "hover", "duration_s": 1.0e6}}


def shifting_reference(W: np.ndarray, tmin: np.ndarray, tmax: np.ndarray,
                       w: np.ndarray) -> float:
    """Hyperplane shifting written independently: normals from SVD null spaces."""
    d, m = W.shape
    gamma = np.inf
    center, half = 0.5 * (tmin + tmax), 0.5 * (tmax - tmin)
    for cols in itertools.combinations(range(m), d - 1):
        sub = W[:, cols]
        sv = np.linalg.svd(sub, compute_uv=False)
        if sv[-1] <= 1e-9 * sv[0]:
            continue
        normal = np.linalg.svd(sub.T)[2][-1]
        gamma = min(gamma, np.abs(normal @ W) @ half - abs(normal @ (w - W @ center)))
    return float(gamma)


@pytest.mark.parametrize(("d", "m"), [(3, 3), (3, 4), (3, 6), (6, 6), (6, 7), (6, 8)])
def test_zonotope_margin_equals_hyperplane_shifting(d, m):
    rng = np.random.default_rng(100 * d + m)
    for _ in range(40):
        W, tmin, tmax, w = random_case(rng, d, m)
        assert capacity_margin(W, tmin, tmax, w) == pytest.approx(
            shifting_reference(W, tmin, tmax, w), abs=1e-9)


def test_packed_margin_of_random_acts_states_equals_hyperplane_shifting():
    """The kernel's assembly (u, W, box, w from a state) and margin, for many states."""
    model = acts_model(1.15)
    floats, ints = pack_model(model)
    rng = np.random.default_rng(3)
    signs = []
    for _ in range(300):
        load = rng.normal(size=3)
        theta, phi = rng.uniform(0.1, 1.2, 3), AZ + rng.normal(0.0, 0.5, 3)
        dirs = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
                         np.cos(theta)], axis=1)
        quads = load + model.lengths[:, None] * dirs
        acc = rng.normal(size=3) * 2.0
        gamma = packed_margin(floats, ints, quads, load, np.eye(3), acc)
        u = (quads - load) / np.linalg.norm(quads - load, axis=1, keepdims=True)
        a = model.quad_mass[:, None] * (model.g_vec - acc)
        ua = np.sum(u * a, axis=1)
        root = np.sqrt(ua**2 - np.sum(a * a, axis=1) + model.max_thrust**2)
        w = model.load_mass * (acc - model.g_vec)
        ref = shifting_reference(u.T, np.maximum(ua - root, 0.0), ua + root, w)
        assert gamma == pytest.approx(ref, abs=1e-9)
        assert gamma == pytest.approx(system_capacity_margin(model, quads, load, load_acc=acc),
                                      abs=1e-12)
        signs.append(gamma > 0)
    assert 30 < sum(signs) < 290  # inside and outside cases both compared


def test_box_distance_of_rank_deficient_W_equals_bounded_least_squares():
    rng = np.random.default_rng(5)
    for m in (3, 4, 5):
        for _ in range(20):
            W = rng.normal(size=(3, 2)) @ rng.normal(size=(2, m))  # rank 2
            tmin = rng.uniform(0, 1, m)
            tmax = tmin + rng.uniform(0.5, 2.0, m)
            w = rng.normal(size=3) * 3
            ref = lsq_linear(W, w, bounds=(tmin, tmax), tol=1e-14)
            expected = np.linalg.norm(W @ ref.x - w)
            assert box_distance(W, tmin, tmax, w) == pytest.approx(expected, abs=1e-7)
            assert capacity_margin(W, tmin, tmax, w) == pytest.approx(
                -expected if expected > 1e-9 else 0.0, abs=1e-7)


def test_coupled_square_margin_matches_support_method_and_cvxpy():
    """Fly-Crane-like (coupled, W 6 x 6): inside vs the support-function method, outside
    vs cvxpy's distance, and the packed (kernel) path vs the numpy API."""
    model, quads, load = flycrane_like()
    floats, ints = pack_model(model)
    rng = np.random.default_rng(11)
    inside = outside = 0
    for _ in range(16):
        q = quads + 0.12 * rng.normal(size=(3, 3))
        acc = rng.normal(size=3) * [1.0, 1.0, 3.0]
        u = model.cable_directions(q, load)
        space = TensionSpace.from_model(model, u, 0.0, acc)
        W, w = model.wrench_matrix(u), model.required_wrench(acc)
        gamma = square_margin(W, space, w)
        if gamma > 0:
            inside += 1
            assert gamma == pytest.approx(support_margin(W, space, w), abs=1e-6)
        else:
            outside += 1
            assert -gamma == pytest.approx(cvxpy_set_distance(W, space, w), abs=1e-6)
        assert packed_margin(floats, ints, q, load, np.eye(3), acc) == pytest.approx(
            gamma, abs=1e-9)
    assert inside >= 3 and outside >= 3
    W3, space3 = coupled_space_3d(rng)  # d = 3, one coupled pair
    for t in ([3.0, 4.0, 5.0], [30.0, 1.0, 1.0]):
        w3 = W3 @ np.array(t)
        g3 = square_margin(W3, space3, w3)
        ref = support_margin(W3, space3, w3) if g3 > 0 else -cvxpy_set_distance(W3, space3, w3)
        assert g3 == pytest.approx(ref, abs=1e-6)


def _env(system: str, **kwargs):
    env_id = {"acts": "multilift/ACTS-v1", "flycrane": "multilift/FlyCrane-v1"}[system]
    return gym.make(env_id, scenario=LONG_HOVER, **kwargs).unwrapped


@pytest.mark.parametrize("system", ["acts", "flycrane"])
@pytest.mark.parametrize("fidelity", ["rigid_body", "ideal_thrust"])
def test_step_margin_equals_numpy_api_and_leaves_default_step_unchanged(system, fidelity):
    on = _env(system, fidelity=fidelity, compute_capacity_margin=True)
    off = _env(system, fidelity=fidelity)
    rng = np.random.default_rng(1)
    obs_on, info = on.reset(seed=4)
    obs_off, _ = off.reset(seed=4)
    assert np.array_equal(obs_on, obs_off)
    assert info["capacity_margin"] == pytest.approx(on.capacity_margin(), abs=1e-9)
    for _ in range(40):
        a = rng.uniform(-0.3, 0.3, on.action_space.shape)
        o1, r1, _, _, info = on.step(a)
        o2, r2, _, _, info_off = off.step(a)
        assert np.array_equal(o1, o2) and r1 == r2  # default layout and reward, bit for bit
        assert "capacity_margin" not in info_off
        state = on.physical_state()  # read from MjData, not from the kernel's row
        rot = quats_to_rots(state["load_quat"]) if on.truth.d == 6 else None
        ref = system_capacity_margin(on.truth, state["quad_pos"], state["load_pos"],
                                     load_rot=rot, load_acc=on.reference().acc[:3])
        assert info["capacity_margin"] == pytest.approx(ref, abs=1e-9)
        assert info["capacity_margin"] == pytest.approx(on.capacity_margin(), abs=1e-9)
        assert info["reward_capacity_margin"] == 0.0


@pytest.mark.parametrize("system", ["acts", "flycrane"])
def test_margin_observation_and_reward_options(system):
    base = _env(system, compute_capacity_margin=True)
    width = 3.0
    env = _env(system, compute_capacity_margin=True, observe_capacity_margin=True,
               reward_weights={"capacity_margin": 0.25}, reward_widths={"capacity_margin_n": width})
    n, m = env.truth.n, env.truth.m
    assert env.observation_space.shape[0] == base.observation_space.shape[0] + m + 1
    f_bar = env.config.quadrotor.max_thrust
    rng = np.random.default_rng(2)
    o_base, _ = base.reset(seed=1)
    obs, info = env.reset(seed=1)
    for _ in range(20):
        a = rng.uniform(-0.2, 0.2, env.action_space.shape)
        o_base, r_base, *_ = base.step(a)
        obs, r, term, _, info = env.step(a)
        assert np.array_equal(obs[: o_base.size], o_base)  # the default layout is a prefix
        gamma = info["capacity_margin"]
        assert obs[-m - 1] == pytest.approx(np.clip(gamma / f_bar, -n, n), rel=1e-6)
        assert np.allclose(obs[-m:], info["cable_tension"] / f_bar, rtol=1e-6, atol=1e-7)
        term_value = 0.0 if term or gamma <= 0 else 0.25 * (1.0 - np.exp(-gamma / width))
        assert info["reward_capacity_margin"] == pytest.approx(term_value, rel=1e-12)
        assert r == pytest.approx(r_base + term_value, rel=1e-12)  # same weights otherwise
        assert env.observation_space.contains(obs)


def test_margin_options_are_checked():
    with pytest.raises(ValueError, match="compute_capacity_margin"):
        _env("acts", observe_capacity_margin=True)
    with pytest.raises(ValueError, match="compute_capacity_margin"):
        _env("acts", reward_weights={"capacity_margin": 0.1})
    with pytest.raises(TypeError, match="observe_capacity_margin"):
        _env("acts", compute_capacity_margin=True, observe_capacity_margin="yes")


@pytest.mark.parametrize("system", ["acts", "flycrane"])
def test_batch_info_has_the_single_envs_margin(system):
    env_id = {"acts": "multilift/ACTS-v1", "flycrane": "multilift/FlyCrane-v1"}[system]
    venv = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point",
                        scenario=LONG_HOVER, compute_capacity_margin=True)
    singles = [_env(system, compute_capacity_margin=True) for _ in range(3)]
    venv.reset(seed=7)
    for i, s in enumerate(singles):
        s.reset(seed=7 + i)
    rng = np.random.default_rng(0)
    for _ in range(10):
        a = rng.uniform(-0.2, 0.2, venv.action_space.shape)
        _, _, _, _, info = venv.step(a)
        gammas = [s.step(a[i])[4]["capacity_margin"] for i, s in enumerate(singles)]
        assert np.array_equal(info["capacity_margin"], gammas)
        assert np.all(info["reward_capacity_margin"] == 0.0)
    venv.close()


def test_kernel_margin_column_is_nan_when_off():
    env = _env("acts")
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape))
    assert np.isnan(env._kernel.scalars[0, kl.S_CAPACITY_MARGIN])
    assert isinstance(env.truth, CableSystemModel)
