"""Without Ray, every scale-out command says what to install, before it touches a file."""

import importlib.util

import pytest

from multilift.cli import main

pytestmark = pytest.mark.skipif(importlib.util.find_spec("ray") is not None,
                                reason="Ray is installed (the distributed tests cover it)")


@pytest.mark.parametrize("command", [
    ["bench", "--ray", "--scenarios", "acts/hover", "--seeds", "1"],
    ["train", "--backend", "rllib", "CONFIG"],
    ["sweep", "CONFIG"],
])
def test_scale_out_without_ray_says_how_to_install(command, tmp_path, capsys):
    (tmp_path / "runs.jsonl").write_text("kept\n")
    command = [str(tmp_path / "absent.yaml") if c == "CONFIG" else c for c in command]
    if command[0] == "bench":
        command += ["--out", str(tmp_path)]
    assert main(command) == 2
    assert "pip install 'multilift[distributed]'" in capsys.readouterr().err
    assert (tmp_path / "runs.jsonl").read_text() == "kept\n"  # the journal untouched
