"""backstepping-gamma: the tilted cone family, the shaper's bounds and margin in flight."""

from pathlib import Path

import numpy as np
import pytest

from multilift.configs.schema import load_system_config
from multilift.controllers.acts_backstepping_gamma import ShaperSettings, default_settings
from multilift.controllers.registry import get_controller_spec
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.wrench import margin_from_directions, symmetric_directions
from multilift.envs.models.wrench.shapes import ShapeFamily, best_shape, within_bounds
from multilift.evaluation.episodes import make_env
from multilift.evaluation.experiments import dynamic_scenario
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
