"""Shared test set-up.

Headless rendering: choose MuJoCo's OpenGL backend (EGL, else OSMesa, where the library
exists; never over a ``DISPLAY`` or a ``MUJOCO_GL`` already set) before any test module
imports ``mujoco``, which reads ``MUJOCO_GL`` once, at import.
"""

import pytest

from multilift.envs.sim.gl import configure_headless_gl

configure_headless_gl()


@pytest.fixture(scope="module")
def local_ray():
    """A local Ray of 2 CPUs (small object store, no dashboard) for a test module's tests,
    started as ``multilift ... --ray`` starts one, and shut down after the module."""
    ray = pytest.importorskip("ray")
    from multilift.evaluation.ray_session import ray_session

    with ray_session("local", num_cpus=2):
        yield ray
