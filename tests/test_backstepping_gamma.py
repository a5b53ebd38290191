"""backstepping-gamma: the tilted cone family, the shaper's bounds and margin in flight."""

from pathlib import Path

import numpy as np
import pytest

from multilift.configs.schema import load_system_config
from multilift.controllers.acts_backstepping_gamma import ShaperSettings, default_settings
from multilift.controllers.registry import get_controller_spec
from multilift.envs.models.acts_geometry import unit_vectors
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.reference import Reference
from multilift.envs.models.wrench import margin_from_directions, symmetric_directions
from multilift.envs.models.wrench.shapes import ShapeFamily, best_shape, within_bounds
from multilift.evaluation.episodes import make_env, run_episode
from multilift.evaluation.experiments import dynamic_scenario, failure_index
from multilift.evaluation.policies import ControllerPolicy

AZIMUTHS = np.radians([0.0, 120.0, 240.0])
SETTINGS = ShaperSettings.model_validate(default_settings())


def family() -> ShapeFamily:
    model = CableSystemModel.from_config(load_system_config("acts"))
    return ShapeFamily.from_model(model, AZIMUTHS, SETTINGS.bounds())


def test_the_cone_family_and_its_compiled_margin_are_the_wrench_library_s() -> None:
    fam = family()
    model = CableSystemModel.from_config(load_system_config("acts"))
    untilted = fam.directions(np.radians(40.0), np.zeros(2))
    assert np.allclose(untilted, symmetric_directions(np.radians(40.0), AZIMUTHS))
    rng = np.random.default_rng(0)
    for _ in range(5):
        theta_c, tilt = rng.uniform(0.5, 1.2), rng.uniform(-0.4, 0.4, 2)
        acc = rng.uniform(-4.0, 4.0, 3)
        u = fam.directions(theta_c, tilt)
        assert np.allclose(np.linalg.norm(u, axis=1), 1.0)
        assert fam.margin(theta_c, tilt, acc) == pytest.approx(
            margin_from_directions(model, u, load_acc=acc), abs=1e-9)


def closed_form_margin(model: CableSystemModel, u: np.ndarray, load_acc: np.ndarray,
                       quad_acc: np.ndarray) -> float:
    """gamma of three cables on a point mass: the zonotope is a parallelepiped.

    Its facet pair k has the normal n_k of u_j x u_l; along n_k the set spans
    ``[lo_k, hi_k] |n_k . u_k|``, so gamma = min_k |n_k . u_k| min(hi_k - t_k, t_k - lo_k)
    with t = W^-1 w and [lo_k, hi_k] the thrust circle's cut of cable k (apparent weight
    ``m_k (g - xdd_k)`` of its own quadrotor).
    """
    g = np.array([0.0, 0.0, -model.gravity])
    t = np.linalg.solve(u.T, model.load_mass * (load_acc - g))
    gamma = np.inf
    for k in range(3):
        j, l_ = [i for i in range(3) if i != k]
        n = np.cross(u[j], u[l_])
        n /= np.linalg.norm(n)
        a = model.quad_mass[k] * (g - quad_acc[k])
        ua = u[k] @ a
        disc = ua**2 - a @ a + model.max_thrust[k] ** 2
        if disc < 0.0 or ua + np.sqrt(disc) < 0.0:
            return -np.inf  # no tension this quadrotor can hold
        lo, hi = max(0.0, ua - np.sqrt(disc)), ua + np.sqrt(disc)
        gamma = min(gamma, abs(n @ u[k]) * min(hi - t[k], t[k] - lo))
    return float(gamma)


def test_the_compiled_margin_counts_each_quadrotor_s_own_acceleration() -> None:
    fam = family()
    model = CableSystemModel.from_config(load_system_config("acts"))
    rng = np.random.default_rng(1)
    signs = []
    for _ in range(20):
        theta_c, tilt = rng.uniform(0.5, 1.2), rng.uniform(-0.4, 0.4, 2)
        u = fam.directions(theta_c, tilt)
        load_acc, quad_acc = rng.uniform(-5.0, 5.0, 3), rng.uniform(-4.0, 4.0, (3, 3))
        gamma = fam.margins(u[None], load_acc, quad_acc[None])[0]
        assert gamma == pytest.approx(closed_form_margin(model, u, load_acc, quad_acc),
                                      abs=1e-9)
        assert gamma == pytest.approx(margin_from_directions(
            model, u, load_acc=load_acc, quad_acc=quad_acc), abs=1e-9)
        signs.append(np.sign(gamma))
        assert np.isfinite(gamma)
        # quadrotors accelerating with the load: the default
        with_load = fam.margins(u[None], load_acc, np.tile(load_acc, (1, 3, 1)))[0]
        assert with_load == fam.margins(u[None], load_acc)[0]
    assert -1.0 in signs and 1.0 in signs  # inside and outside the wrench set


def sinusoid_reference(t: float, acc: float, theta_deg: float = 45.0) -> Reference:
    """The dynamic-limit reference: x_p = 0.5 cos(w t), peak acceleration ``acc``."""
    w = np.sqrt(acc / 0.5)
    c = np.radians([0.0, theta_deg, 120.0, theta_deg, 240.0, theta_deg])
    return Reference(t, np.array([0.5 * np.cos(w * t), 0.0, 1.0, *c]),
                     np.array([-0.5 * w * np.sin(w * t), 0.0, 0.0, *np.zeros(6)]),
                     np.array([-acc * np.cos(w * t), 0.0, 0.0, *np.zeros(6)]))


def test_the_shaper_s_quadrotor_accelerations_are_its_positions_second_differences() -> None:
    cfg = load_system_config("acts", load={"mass": 0.65})
    ctrl = get_controller_spec("backstepping-gamma").build(cfg, None)
    lengths = CableSystemModel.from_config(cfg).lengths
    dt, positions, accelerations, moved = 0.01, [], [], []
    for k in range(300):
        given = sinusoid_reference(k * dt, 6.0)
        ref = ctrl.shape_reference(given)
        u = unit_vectors(ref.pos[3:])
        positions.append(ref.pos[:3] + lengths[:, None] * u)
        accelerations.append(ctrl.quad_acc.copy())
        moved.append(ref is not given)
    x, a = np.array(positions), np.array(accelerations)
    fd = (x[2:] - 2.0 * x[1:-1] + x[:-2]) / dt**2
    shaped = np.array(moved[1:-1])
    assert shaped.sum() > 250  # it shaped (tilted) for most of the run
    scale = np.abs(fd).max()
    # The shaper's tilt rates are backward differences: they lag the centred ones by about
    # a control step (dt w^3 beta ~ 0.2 m/s^2 here); without DKM2's l_i uddot_i term the
    # miss would be the load's 6 m/s^2.
    miss = np.abs(fd - a[1:-1]).max(axis=(1, 2))[shaped]
    assert miss.max() < 0.08 * scale
    # The tilt follows the acceleration: the load swings under the quadrotors, whose
    # centre moves less than the load's 0.5 m.
    assert np.abs(x[150:, :, 0].mean(axis=1)).max() < 0.6 * 0.5


def test_the_shaper_flies_the_reference_bit_for_bit_above_its_reserve() -> None:
    cfg = load_system_config("acts", load={"mass": 0.65})
    ctrl = get_controller_spec("backstepping-gamma").build(cfg, None)
    for k in range(50):
        ref = sinusoid_reference(k * 0.01, 0.5)
        assert ctrl.shape_reference(ref) is ref
    assert ctrl.reference_margin > SETTINGS.gamma_reserve_n


def test_the_best_tilted_cone_beats_every_upright_one_under_acceleration() -> None:
    fam = family()
    acc = np.array([6.0, 0.0, 0.0])
    theta_c, tilt, gamma = best_shape(fam, acc)
    assert within_bounds(fam.directions(theta_c, tilt), fam.lengths, fam.bounds)
    lo, hi = fam.cone_range
    upright = [fam.margin(th, np.zeros(2), acc) for th in np.linspace(lo, hi, 50)]
    assert gamma > max(upright) + 1.0 and tilt[0] > 0.0  # leaning into the acceleration


@pytest.mark.integration
def test_the_shaper_keeps_its_bounds_and_never_has_less_margin_than_the_fixed_shape() -> None:
    scenario = dynamic_scenario(45.0, 5.0)
    scenario["task"]["duration_s"] = 4.0
    env = make_env("acts", scenario, "thrust_vector")
    u = env.unwrapped
    ctrl = get_controller_spec("backstepping-gamma").build(u.nominal_config(), None)
    policy = ControllerPolicy(ctrl, env)
    policy.reset()
    obs, _ = env.reset(seed=0)
    fam, shapes, gained = family(), [], []
    while True:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, _ = env.step(action)
        shaped = ctrl.shaped
        c = shaped.pos[3:]
        shapes.append(np.stack([np.cos(c[0::2]) * np.sin(c[1::2]),
                                np.sin(c[0::2]) * np.sin(c[1::2]), np.cos(c[1::2])], axis=1))
        # gamma of the flown shape and of the fixed one, for the same required wrench
        assert ctrl.shape_margin >= ctrl.reference_margin - 1e-9, shaped.time
        gained.append(ctrl.shape_margin - ctrl.reference_margin)
        if terminated or truncated:
            break
    assert within_bounds(np.array(shapes), fam.lengths, fam.bounds).all()
    assert max(gained) > 0.5  # it did change the shape where it mattered


@pytest.mark.integration
def test_on_hover_it_flies_backstepping_s_thrusts_bit_for_bit() -> None:
    actions = {}
    for name in ("backstepping", "backstepping-gamma"):
        env = make_env("acts", "acts/hover", "thrust_vector")
        ctrl = get_controller_spec(name).build(env.unwrapped.nominal_config(), None)
        policy = ControllerPolicy(ctrl, env)
        policy.reset()
        obs, _ = env.reset(seed=0)
        flown = []
        for _ in range(200):
            action, _ = policy.predict(obs)
            obs, *_ = env.step(action)
            flown.append(action)
        actions[name] = np.array(flown)
        env.close()
    assert np.array_equal(actions["backstepping"], actions["backstepping-gamma"])


POLICY = Path(__file__).resolve().parents[1] / "training" / "policies" / "acts-hover-ppo"


@pytest.mark.integration
def test_the_limit_experiments_take_the_new_controller_and_a_policy(tmp_path, monkeypatch):
    pytest.importorskip("stable_baselines3")
    from multilift.evaluation import experiments as exp
    from multilift.evaluation.runner import run_benchmark

    # One rung of each ladder (the full ones: tests/test_limit_experiments.py, slow).
    monkeypatch.setattr(exp, "DYNAMIC_ACCELERATIONS", (3.0,))
    monkeypatch.setitem(exp.EXPERIMENTS, "acts/dynamic-limit",
                        (exp.dynamic_limit_row, (45.0,)))
    doc = run_benchmark(out_dir=tmp_path, controllers=["backstepping", "backstepping-gamma"],
                        policy_path=str(POLICY), experiment_names=["acts/dynamic-limit"],
                        progress=False)
    assert doc["runs"] == []  # --experiments without --scenarios: only the experiments
    rows = doc["experiments"]["acts/dynamic-limit"]
    assert [r["controller"] for r in rows] == ["backstepping", "backstepping-gamma",
                                               "policy:acts-hover-ppo"]
    for row in rows:
        assert set(row) == set(rows[0])
        assert row["analysis_limit_m_s2"] > 5.0  # tilted cones hold past the fixed limit
        if row["fail_acceleration_m_s2"] is not None:
            assert len(row["theta_at_failure_deg"]) == 3
            assert row["best_gamma_at_fail_n"] > 0.0  # some shape could have held it
    summary = (tmp_path / "summary.md").read_text()
    assert "backstepping-gamma" in summary and "policy:acts-hover-ppo" in summary
    with pytest.raises(ValueError, match="--experiments"):
        run_benchmark(out_dir=tmp_path / "bad", controllers=["robust-kinematic"],
                      experiment_names=["acts/dynamic-limit"], progress=False)


@pytest.mark.integration
def test_it_holds_a_rung_where_the_fixed_shape_is_lost() -> None:
    """35 deg start at 4 m/s^2: fixed backstepping loses the load, the shaper holds it."""
    scenario = dynamic_scenario(35.0, 4.0)
    scenario["task"]["duration_s"] = 4.0
    lost = {name: failure_index(run_episode("acts", name, scenario, 0))
            for name in ("backstepping", "backstepping-gamma")}
    assert lost["backstepping"] is not None and lost["backstepping-gamma"] is None, lost
