"""Shared test set-up.

Headless rendering: choose MuJoCo's OpenGL backend (EGL, else OSMesa, where the library
exists; never over a ``DISPLAY`` or a ``MUJOCO_GL`` already set) before any test module
imports ``mujoco``, which reads ``MUJOCO_GL`` once, at import.
"""

from multilift.envs.sim.gl import configure_headless_gl

configure_headless_gl()
