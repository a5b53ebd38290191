"""Headless OpenGL for MuJoCo's offscreen renderer (``render_mode="rgb_array"``).

MuJoCo picks its OpenGL backend from ``MUJOCO_GL`` once, when ``mujoco`` is first
imported, and with ``MUJOCO_GL=osmesa`` set but no OSMesa library installed ``import
mujoco`` itself fails. :func:`configure_headless_gl` therefore chooses a backend only
where its library exists, and only where the user has not decided: it never overrides
``MUJOCO_GL`` and does nothing when ``DISPLAY`` is set (GLFW works there). It runs when
:mod:`multilift.envs` is imported, which every module of the package that imports
``mujoco`` lies under, so the choice is made before the package's first ``import mujoco``
whatever the import order. This module imports nothing but the standard library.

:func:`multilift.envs.sim.gl.offscreen_renderer` makes the renderer (with the hint and the
check here). Where no backend works (GLFW without a display, a backend whose library is
missing) it raises one ``RuntimeError`` saying what to install, and every later call in the
process raises the same error without touching OpenGL again: a second attempt after a
failed GLFW context aborts the interpreter inside MuJoCo (``libc++abi ... recursive
initialization``), which no caller could catch.
"""

from __future__ import annotations

import ctypes.util
import os
import platform
import sys
from typing import Any

#: Backends tried in order, with the shared library each one needs.
_HEADLESS_BACKENDS = (("egl", "EGL"), ("osmesa", "OSMesa"))
#: What to install, said by every backend error.
INSTALL_HINT = (
    "install EGL (Debian/Ubuntu: apt install libegl1; with an NVIDIA GPU its driver's "
    "libEGL) or OSMesa (apt install libosmesa6) and set MUJOCO_GL=egl or MUJOCO_GL=osmesa "
    "before mujoco is imported (multilift sets it itself when MUJOCO_GL is unset and it is "
    "imported first), or run with a display"
)


def configure_headless_gl() -> str | None:
    """Set ``MUJOCO_GL`` to a headless backend whose library is installed.

    Returns:
        The backend set (``"egl"`` or ``"osmesa"``), or ``None`` when nothing was set:
        ``MUJOCO_GL`` already set, a ``DISPLAY`` present, ``mujoco`` already imported
        (too late to choose), or neither libEGL nor libOSMesa found.
    """
    if os.environ.get("MUJOCO_GL") or os.environ.get("DISPLAY"):
        return None
    if "mujoco" in sys.modules:
        return None
    for backend, library in _HEADLESS_BACKENDS:
        if ctypes.util.find_library(library):
            os.environ["MUJOCO_GL"] = backend
            return backend
    return None


def has_display() -> bool:
    """Whether this process can open a window (``render_mode="human"``).

    On Linux that needs an X11 or Wayland display (``DISPLAY`` or ``WAYLAND_DISPLAY``);
    macOS and Windows always have one.
    """
    if platform.system() != "Linux":
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def available_render_modes() -> list[str]:
    """The render modes this process can honour: ``rgb_array``, and ``human`` with a display."""
    return ["rgb_array", "human"] if has_display() else ["rgb_array"]


def _known_problem(mujoco: Any) -> str | None:
    """Why the backend mujoco chose at import cannot work here, where that is known.

    GLFW on Linux needs an X11 or Wayland display; trying it without one leaves MuJoCo in
    a state where the next try aborts the process, so it is not tried at all.
    """
    context = getattr(mujoco, "GLContext", None)
    module = getattr(context, "__module__", "") or ""
    if platform.system() == "Linux" and module.endswith("glfw") and not has_display():
        found = [lib for _, lib in _HEADLESS_BACKENDS if ctypes.util.find_library(lib)]
        late = (f"; lib{found[0]} is installed, but mujoco was imported before multilift "
                "could choose it" if found and not os.environ.get("MUJOCO_GL") else "")
        return f"MuJoCo chose GLFW, which needs a display, and DISPLAY is unset{late}"
    return None
