"""Decentralized baselines: one controller copy per quadrotor on its own view."""

import numpy as np
import pytest

from multilift.controllers.registry import get_controller_spec
from multilift.evaluation.episodes import run_episode
from multilift.evaluation.policies import SYSTEM_IDS

pytestmark = pytest.mark.integration

PAIRS = [("acts", "backstepping", "acts/trig-50hz-noise"),
         ("flycrane", "robust-kinematic", "flycrane/nominal")]


def _scenario(base, duration, gains=None):
    system = base.partition("/")[0]
    scen = {"base": base, "name": f"{system}/decentralized-test",
            "task": {"duration_s": duration}}
    if gains:
        scen["controller_gains"] = gains
    return scen


@pytest.mark.parametrize(("system", "central", "base"), PAIRS)
def test_perfect_links_reproduce_the_centralized_baseline_exactly(system, central, base):
    scen = _scenario(base, 2.0)
    ref = run_episode(system, central, scen, seed=3)
    dec = run_episode(system, f"{central}-decentralized", scen, seed=3)
    for series in ("position_error", "coordinate_error", "reference"):
        np.testing.assert_array_equal(getattr(dec.recorder, series),
                                      getattr(ref.recorder, series), err_msg=series)
    assert dec.metrics == ref.metrics


@pytest.mark.parametrize(("system", "central", "base"), PAIRS)
def test_batched_views_equal_single_calls(system, central, base):
    import gymnasium as gym

    env = gym.make(SYSTEM_IDS[system],
                   scenario=base).unwrapped
    meas, refs = [], []
    for seed in range(3):
        env.reset(seed=seed)
        meas.append(env.measurement())
        refs.append(env.reference())
    for variant in ("decentralized", "nc"):
        ctrl = get_controller_spec(f"{central}-{variant}").build(env.nominal_config(), None)
        singles = np.stack([ctrl.compute(m, r) for m, r in zip(meas, refs, strict=True)])
        batch = {k: np.stack([m[k] for m in meas]) for k in meas[0]}
        ref = type(refs[0])(0.0, *(np.stack([getattr(r, f) for r in refs])
                                   for f in ("pos", "vel", "acc")))
        np.testing.assert_allclose(ctrl.compute(batch, ref), singles, rtol=0, atol=1e-12)
        centralized = get_controller_spec(central).build(env.nominal_config(), None)
        if variant == "decentralized":
            np.testing.assert_array_equal(singles[0], centralized.compute(meas[0], refs[0]))


def test_nc_uses_desired_states_and_still_flies():
    scen = _scenario("acts/trig-50hz", 4.0)
    ref = run_episode("acts", "backstepping", scen, seed=1)
    nc = run_episode("acts", "backstepping-nc", scen, seed=1)
    assert not nc.metrics["crashed"]
    assert nc.metrics["rms_position_error_m"] != ref.metrics["rms_position_error_m"]
    assert nc.metrics["rms_position_error_m"] < 0.1


def test_communication_loss_and_agent_noise_degrade_it():
    name = "backstepping-decentralized"
    perfect = run_episode("acts", name, _scenario("acts/trig-50hz", 4.0), seed=1)
    lossy = run_episode("acts", name, _scenario("acts/trig-50hz", 4.0, {
        name: {"communication": {"delay_steps": 10, "drop_rate": 0.8}}}), seed=1)
    noisy = run_episode("acts", name, _scenario("acts/trig-50hz", 4.0, {
        name: {"agent_noise": {"position_m": 0.005, "velocity_m_s": 0.05}}}), seed=1)
    base = perfect.metrics["rms_position_error_m"]
    assert lossy.metrics["rms_position_error_m"] > 1.2 * base
    assert noisy.metrics["rms_position_error_m"] > 1.2 * base
    again = run_episode("acts", name, _scenario("acts/trig-50hz", 4.0, {
        name: {"agent_noise": {"position_m": 0.005, "velocity_m_s": 0.05}}}), seed=1)
    assert again.metrics == noisy.metrics  # the agents' draws restart from their seed


def test_bad_options_are_named():
    from multilift.configs.schema import load_system_config

    cfg = load_system_config("acts", None)
    spec = get_controller_spec("backstepping-decentralized")
    with pytest.raises(ValueError, match="agent_noise"):
        spec.build(cfg, {"agent_noise": {"angle": 1.0}})
    with pytest.raises(ValueError, match="drop_rate"):
        spec.build(cfg, {"communication": {"drop_rate": -1}})
    ctrl = spec.build(cfg, {"k_p": 20.0, "seed": 4})
    assert ctrl.base.gains.k_p[0] == 20.0 and ctrl.seed == 4
