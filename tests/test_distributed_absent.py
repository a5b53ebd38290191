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


def test_a_folder_named_ray_is_not_taken_for_ray(tmp_path, monkeypatch, capsys):
    """Ray's own session folder, /tmp/ray, imports as a namespace package from /tmp."""
    (tmp_path / "ray").mkdir()
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(__import__("sys").modules, "ray", raising=False)
    out = tmp_path / "out"
    assert main(["bench", "--ray", "--scenarios", "acts/hover", "--seeds", "1",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "not the package" in err and "pip install 'multilift[distributed]'" in err
