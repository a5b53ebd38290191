"""Offscreen rendering (``render_mode="rgb_array"``), headless through EGL or OSMesa.

The GL tests skip, saying why, only where no OpenGL context can be created at all.
``tests/conftest.py`` picks the headless backend before ``mujoco`` is imported.
"""

from __future__ import annotations

import os

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import multilift  # noqa: F401  (registers the ids)
from multilift.envs.sim import gl

pytestmark = pytest.mark.render

_TINY = "<mujoco><worldbody><geom type='sphere' size='0.1'/></worldbody></mujoco>"


def _gl_problem() -> str | None:
    """Why no OpenGL context can be made here, or None if one can."""
    try:
        renderer = mujoco.Renderer(mujoco.MjModel.from_xml_string(_TINY), 16, 16)
    except Exception as err:  # noqa: BLE001  (any backend failure means: no GL here)
        return f"no OpenGL context (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}): {err}"
    renderer.close()
    return None


_PROBLEM = _gl_problem()
needs_gl = pytest.mark.skipif(_PROBLEM is not None, reason=_PROBLEM or "")


@pytest.fixture
def env():
    e = gym.make("multilift/ACTS-v1", render_mode="rgb_array", compute_capacity_margin=False)
    e.reset(seed=0)
    yield e
    e.close()


@needs_gl
def test_frame_is_an_image_of_the_scene(env) -> None:
    frame = env.render()
    height, width = env.unwrapped._render_size
    assert frame.shape == (height, width, 3)
    assert frame.dtype == np.uint8
    assert frame.std() > 10.0  # not blank


@needs_gl
def test_frames_follow_the_scene_and_the_camera(env) -> None:
    first = env.render().astype(int)
    assert np.array_equal(env.render(), first)  # same state, same frame
    # The team falls (no thrust): the frame changes with the state.
    for _ in range(30):
        env.step(-np.ones(env.action_space.shape))
    fallen = env.render().astype(int)
    assert np.mean(np.any(fallen != first, axis=2)) > 0.005
    # Moving the camera changes the frame too (camera poses are computed in mj_camlight).
    u = env.unwrapped
    u.model.cam_pos[u.model.camera("track").id] += [1.0, 1.0, 0.5]
    mujoco.mj_camlight(u.model, u.data)
    moved = env.render().astype(int)
    assert np.mean(np.any(moved != fallen, axis=2)) > 0.05


def test_every_cable_is_drawn_as_finite_geometry(env) -> None:
    # No GL needed: the abstract scene. mujoco 4.0.1 draws a near-taut tendon with a lower
    # limit of 0 as a catenary whose solver returns NaN, and the cable vanished.
    u = env.unwrapped
    scene = mujoco.MjvScene(u.model, maxgeom=1000)
    camera = mujoco.MjvCamera()
    mujoco.mjv_updateScene(
        u.model, u.data, mujoco.MjvOption(), None, camera, mujoco.mjtCatBit.mjCAT_ALL, scene
    )
    tendons = [g for g in scene.geoms[: scene.ngeom] if g.objtype == mujoco.mjtObj.mjOBJ_TENDON]
    assert sorted({g.objid for g in tendons}) == list(range(u.truth.m))
    for g in tendons:
        assert np.all(np.isfinite(g.pos)) and np.all(np.isfinite(g.size))


def test_headless_gl_never_overrides_the_user(monkeypatch) -> None:
    monkeypatch.setenv("MUJOCO_GL", "glfw")
    assert gl.configure_headless_gl() is None
    assert os.environ["MUJOCO_GL"] == "glfw"
    monkeypatch.delenv("MUJOCO_GL")
    monkeypatch.setenv("DISPLAY", ":0")
    assert gl.configure_headless_gl() is None
    assert "MUJOCO_GL" not in os.environ


def test_headless_gl_picks_an_installed_library(monkeypatch) -> None:
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    # Too late once mujoco is imported (as here): nothing is set.
    assert gl.configure_headless_gl() is None
    monkeypatch.delitem(__import__("sys").modules, "mujoco")
    found = {"EGL": None, "OSMesa": "libOSMesa.so.8"}
    monkeypatch.setattr(gl.ctypes.util, "find_library", found.get)
    assert gl.configure_headless_gl() == "osmesa"
    assert os.environ["MUJOCO_GL"] == "osmesa"
    monkeypatch.delenv("MUJOCO_GL")
    found["EGL"] = "libEGL.so.1"
    assert gl.configure_headless_gl() == "egl"
    monkeypatch.delenv("MUJOCO_GL")
    found.update(EGL=None, OSMesa=None)
    assert gl.configure_headless_gl() is None
    assert "MUJOCO_GL" not in os.environ
