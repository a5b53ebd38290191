"""MuJoCo layer: scene building (MjSpec), compiled onboard loops, the simulation object."""

from multilift.envs.sim.gl import configure_headless_gl

# Before any module of this package imports mujoco: MUJOCO_GL is read at import time.
configure_headless_gl()
