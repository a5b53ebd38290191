"""Headless OpenGL for MuJoCo's offscreen renderer (``render_mode="rgb_array"``).

MuJoCo picks its OpenGL backend from ``MUJOCO_GL`` once, when ``mujoco`` is first
imported, and with ``MUJOCO_GL=osmesa`` set but no OSMesa library installed ``import
mujoco`` itself fails. :func:`configure_headless_gl` therefore chooses a backend only
where its library exists, and only where the user has not decided: it never overrides
``MUJOCO_GL`` and does nothing when ``DISPLAY`` is set (GLFW works there). It lives in
:mod:`multilift.envs.gl_backend` and runs when :mod:`multilift.envs` is imported, before
any module of this package imports ``mujoco``; this module re-exports it.
"""

from __future__ import annotations

import ctypes.util  # noqa: F401  (tests patch ctypes.util.find_library through here)
import os
from typing import Any

from multilift.envs.gl_backend import (  # noqa: F401  (re-exported)
    _HEADLESS_BACKENDS,
    INSTALL_HINT,
    _known_problem,
    configure_headless_gl,
)

#: The first backend failure of this process (its message), raised again by later calls.
_failure: list[str] = []


def offscreen_renderer(model: Any, height: int, width: int) -> Any:
    """A ``mujoco.Renderer`` of ``model`` (height x width), or one clear error.

    Raises:
        RuntimeError: where no OpenGL backend works, saying which one failed and what to
            install; the same error on every later call of this process.
    """
    if _failure:
        raise RuntimeError(_failure[0])
    import mujoco

    problem = _known_problem(mujoco)
    if problem is None:
        try:
            return mujoco.Renderer(model, height, width)
        except Exception as err:  # noqa: BLE001  (any backend failure: report it once)
            problem = f"{type(err).__name__}: {err}"
    backend = os.environ.get("MUJOCO_GL") or "unset, so GLFW"
    _failure.append(f"render_mode='rgb_array' has no working OpenGL backend (MUJOCO_GL: "
                    f"{backend}): {problem}. To render, {INSTALL_HINT}.")
    raise RuntimeError(_failure[0])
