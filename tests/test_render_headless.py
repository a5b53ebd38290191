"""Headless rendering as a user's script meets it: a fresh interpreter, ``MUJOCO_GL`` unset.

Every test runs its script in a subprocess with its own environment (no ``DISPLAY``, no
``MUJOCO_GL``), so neither ``tests/conftest.py`` (which also picks a backend) nor an
earlier ``import mujoco`` in the test process decides anything. The scripts import the
package the way users do, some of them through a module that imports ``mujoco`` first.
"""

from __future__ import annotations

import ctypes.util
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import multilift

ROOT = Path(multilift.__file__).parent
HAS_HEADLESS_LIBRARY = any(ctypes.util.find_library(lib) for lib in ("EGL", "OSMesa"))

RENDER_TWICE = """
import gymnasium as gym
import multilift

env = gym.make("multilift/ACTS-v1", render_mode="rgb_array", render_size=(120, 160))
env.reset(seed=0)
for attempt in range(2):
    try:
        frame = env.render()
        print("FRAME", frame.shape, frame.dtype, int(frame.std() > 0))
    except RuntimeError as err:
        print("ERROR", err)
env2 = gym.make("multilift/FlyCrane-v1", render_mode="rgb_array", render_size=(120, 160))
env2.reset(seed=0)
try:
    print("FRAME", env2.render().shape)
except RuntimeError as err:
    print("ERROR", err)
print("ALIVE")
"""


def run_script(code: str, tmp_path: Path, **env_vars: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items()
           if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY", "PYOPENGL_PLATFORM")}
    env["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT.parent)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])
    env.update(env_vars)
    script = tmp_path / "user_script.py"
    script.write_text(textwrap.dedent(code))
    return subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          env=env, cwd=tmp_path, timeout=300)


@pytest.mark.skipif(not HAS_HEADLESS_LIBRARY, reason="neither libEGL nor libOSMesa installed")
@pytest.mark.parametrize("first_import", [
    "", "import multilift.envs.core.step_kernel", "import multilift.envs.systems.flycrane",
])
def test_render_works_out_of_the_box_whatever_the_import_order(tmp_path, first_import) -> None:
    proc = run_script(f"{first_import}\n{RENDER_TWICE}", tmp_path)
    assert proc.returncode == 0, proc.stderr
    frames = [line for line in proc.stdout.splitlines() if line.startswith("FRAME")]
    assert frames[:2] == ["FRAME (120, 160, 3) uint8 1"] * 2, proc.stdout + proc.stderr
    assert frames[2] == "FRAME (120, 160, 3)" and "ALIVE" in proc.stdout


def _assert_one_clear_error_repeated(proc: subprocess.CompletedProcess) -> None:
    assert proc.returncode == 0, f"rc={proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    assert "recursive initialization" not in proc.stderr
    errors = [line for line in proc.stdout.splitlines() if line.startswith("ERROR")]
    assert len(errors) == 3, proc.stdout + proc.stderr
    assert len(set(errors)) == 1  # the same error each time, for every env
    assert "install EGL" in errors[0] and "OSMesa" in errors[0] and "MUJOCO_GL" in errors[0]
    assert "ALIVE" in proc.stdout


def test_no_backend_installed_raises_the_same_error_twice(tmp_path) -> None:
    """No EGL, no OSMesa (hidden from the library lookup), MUJOCO_GL unset: MuJoCo would
    pick GLFW, whose second failed try aborts the process; here each render() raises."""
    hide = "import ctypes.util\nctypes.util.find_library = lambda name: None\n"
    proc = run_script(hide + RENDER_TWICE, tmp_path)
    _assert_one_clear_error_repeated(proc)
    assert "DISPLAY" in proc.stdout


def test_a_forced_backend_that_does_not_exist_here_raises_twice(tmp_path) -> None:
    """MUJOCO_GL=glfw on a machine without a display: the backend the user forced cannot
    exist here. Unguarded, the second render() aborts (libc++abi, exit 134)."""
    proc = run_script(RENDER_TWICE, tmp_path, MUJOCO_GL="glfw")
    _assert_one_clear_error_repeated(proc)
    assert "MUJOCO_GL: glfw" in proc.stdout


@pytest.mark.skipif(bool(ctypes.util.find_library("OSMesa")), reason="OSMesa is installed")
def test_a_forced_backend_whose_library_is_missing_raises_twice(tmp_path) -> None:
    """MUJOCO_GL=osmesa without libOSMesa: MuJoCo's own error, reported once and repeated."""
    proc = run_script(RENDER_TWICE, tmp_path, MUJOCO_GL="osmesa")
    _assert_one_clear_error_repeated(proc)
    assert "MUJOCO_GL: osmesa" in proc.stdout
