"""``import multilift`` registers the Gymnasium ids without importing MuJoCo or torch."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.unit

_PROBE = """
import json, sys
import gymnasium
import multilift
print(json.dumps({
    "registered": sorted(k for k in gymnasium.registry if k.startswith("multilift/")),
    "entry_point": str(gymnasium.spec("multilift/ACTS-v1").entry_point),
    "heavy": sorted(m for m in ("mujoco", "torch", "numba") if m in sys.modules),
}))
"""


@pytest.fixture(scope="module")
def probe() -> dict:
    """Import multilift in a fresh interpreter and report what it registered and loaded."""
    out = subprocess.run(
        [sys.executable, "-c", _PROBE], capture_output=True, text=True, check=True, timeout=60
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_registers_acts(probe: dict) -> None:
    assert "multilift/ACTS-v1" in probe["registered"]
    # Lazy string entry point: nothing is constructed at import.
    assert probe["entry_point"] == "multilift.envs.systems.acts:ACTSEnv"


def test_import_loads_neither_mujoco_nor_torch(probe: dict) -> None:
    assert "mujoco" not in probe["heavy"]
    assert "torch" not in probe["heavy"]


def test_register_envs_is_idempotent() -> None:
    import gymnasium

    import multilift

    before = dict(gymnasium.registry)
    multilift.register_envs()
    assert dict(gymnasium.registry) == before
