"""PettingZoo conventions the MARL libraries rely on: ``max_cycles``, honourable render
modes, Gymnasium's autoreset names, and the AEC conversion."""

import types
from functools import partial

import numpy as np
import pytest
from pettingzoo.test import api_test, max_cycles_test, render_test
from pettingzoo.utils.conversions import parallel_to_aec

from multilift.envs import parallel_env, parallel_vec_env
from multilift.envs.core.termination import TERMINATION_CODES
from multilift.envs.gl_backend import available_render_modes, has_display
from multilift.envs.multiagent import SYSTEMS

pytestmark = pytest.mark.integration

NAMES = sorted(SYSTEMS)


def as_module(name):
    """What PettingZoo's tests take: a module with ``parallel_env`` and ``env``."""
    make = partial(parallel_env, name)
    return types.SimpleNamespace(parallel_env=make,
                                 env=lambda **kw: parallel_to_aec(make(**kw)))


@pytest.mark.parametrize("name", NAMES)
def test_max_cycles(name):
    max_cycles_test(as_module(name))


@pytest.mark.parametrize("name", NAMES)
def test_max_cycles_truncates_as_the_time_limit(name):
    env = parallel_env(name, max_cycles=3)
    env.reset(seed=0)
    for step in range(3):
        actions = {a: np.zeros(env.action_space(a).shape) for a in env.agents}
        _, _, term, trunc, infos = env.step(actions)
        assert all(trunc.values()) == (step == 2) and not any(term.values())
    assert not env.agents
    assert all(info["termination_code"] == TERMINATION_CODES["time_limit"]
               for info in infos.values())


def test_max_cycles_in_the_batch():
    venv = parallel_vec_env("ACTS", 2, max_cycles=4)
    venv.reset(seed=0)
    ends = [venv.step(np.zeros((2, venv.n_agents, venv.act_dim)))[3].all()
            for _ in range(9)]
    assert ends == [False, False, False, True, False, False, False, False, True]


@pytest.mark.parametrize("bad", [0, -1, 2.5, True, "10"])
def test_bad_max_cycles_is_named(bad):
    with pytest.raises(ValueError, match="max_cycles"):
        parallel_env("ACTS", max_cycles=bad)


def test_render_modes_are_those_this_process_can_honour(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if has_display():  # not Linux: there is always a display
        pytest.skip("this platform always has a display")
    assert available_render_modes() == ["rgb_array"]
    assert parallel_env("ACTS").metadata["render_modes"] == ["rgb_array"]
    monkeypatch.setenv("DISPLAY", ":0")
    assert available_render_modes() == ["rgb_array", "human"]


@pytest.mark.render
def test_render_test_rgb_array(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    try:
        render_test(lambda **kw: parallel_to_aec(parallel_env("ACTS", render_size=(48, 64),
                                                              **kw)))
    except RuntimeError as err:  # no OpenGL backend on this machine
        pytest.skip(str(err))


@pytest.mark.parametrize("name", NAMES)
def test_aec_conversion_passes_api_test(name):
    api_test(parallel_to_aec(parallel_env(name, max_cycles=20)), num_cycles=25)


@pytest.mark.parametrize("mode", ["same_step", "SAME_STEP", "SameStep", "next_step"])
def test_autoreset_mode_by_any_spelling(mode):
    venv = parallel_vec_env("ACTS", 2, autoreset_mode=mode)
    assert venv.autoreset_mode.name == mode.upper().replace("SAMESTEP", "SAME_STEP").replace(
        "NEXTSTEP", "NEXT_STEP")


def test_unknown_autoreset_mode_lists_the_choices():
    with pytest.raises(ValueError, match="NEXT_STEP or SAME_STEP"):
        parallel_vec_env("ACTS", 2, autoreset_mode="disabled")


@pytest.mark.parametrize("name", NAMES)
def test_every_observation_entry_is_bounded_and_observations_stay_inside(name):
    env = parallel_env(name, max_cycles=40)
    observations, _ = env.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(40):
        for agent, obs in observations.items():
            space = env.observation_space(agent)
            assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high)), agent
            assert space.contains(obs), (agent, obs[(obs < space.low) | (obs > space.high)])
        if not env.agents:
            break
        actions = {a: rng.uniform(-0.3, 0.3, env.action_space(a).shape).astype(np.float32)
                   for a in env.agents}
        observations, *_ = env.step(actions)
    env.close()
    state_space = env.state_space
    assert np.all(np.isfinite(state_space.low)) and np.all(np.isfinite(state_space.high))
