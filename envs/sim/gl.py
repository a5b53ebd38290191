"""Headless OpenGL for MuJoCo's offscreen renderer (``render_mode="rgb_array"``).

MuJoCo picks its OpenGL backend from ``MUJOCO_GL`` once, when ``mujoco`` is first
imported, and with ``MUJOCO_GL=osmesa`` set but no OSMesa library installed ``import
mujoco`` itself fails. :func:`configure_headless_gl` therefore chooses a backend only
where its library exists, and only where the user has not decided: it never overrides
``MUJOCO_GL`` and does nothing when ``DISPLAY`` is set (GLFW works there). It runs when
:mod:`multilift.envs.sim` is imported, before this package imports ``mujoco``.
"""

from __future__ import annotations

import ctypes.util
import os
import sys

#: Backends tried in order, with the shared library each one needs.
_HEADLESS_BACKENDS = (("egl", "EGL"), ("osmesa", "OSMesa"))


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
