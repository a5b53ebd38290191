"""Render one picture of every registered multilift env for the documentation site.

Each env is reset with seed 0, flown for a short while at the zero action (the trim, so
the team hovers), and its tracking camera's frame is written as a PNG (640x480, 256 colours) under
``docs/assets/envs/``, named after the id (``multilift/ACTS-v1`` -> ``ACTS-v1.png``).
Rendering is MuJoCo's offscreen renderer (``render_mode="rgb_array"``), headless through
EGL or OSMesa. The PNGs are committed: the site builds from them where OpenGL is missing.

    python docs/scripts/render_envs.py [--out DIR] [--steps N] [ID ...]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ASSETS = Path(__file__).resolve().parents[1] / "assets" / "envs"


def env_ids() -> list[str]:
    """Every multilift id in Gymnasium's registry (``import multilift`` registers them)."""
    import gymnasium

    import multilift  # noqa: F401  (registers the ids)

    return sorted(i for i in gymnasium.registry if i.startswith("multilift/"))


def picture_name(env_id: str) -> str:
    """The PNG file name of an env id: ``multilift/ACTS-v1`` -> ``ACTS-v1.png``."""
    return env_id.split("/", 1)[1] + ".png"


def render(env_id: str, steps: int) -> np.ndarray:
    """One rgb frame (480, 640, 3) of ``env_id`` after ``steps`` trim steps from seed 0."""
    import gymnasium

    env = gymnasium.make(env_id, render_mode="rgb_array")
    try:
        env.reset(seed=0)
        zero = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)
        for _ in range(steps):
            env.step(zero)
        return np.asarray(env.render())
    finally:
        env.close()


def main(argv: list[str] | None = None) -> int:
    """Render the ids asked for (default: all) into ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("ids", nargs="*", help="env ids (default: every multilift id)")
    parser.add_argument("--out", type=Path, default=ASSETS, help="folder for the PNGs")
    parser.add_argument("--steps", type=int, default=20, help="trim steps before the frame")
    args = parser.parse_args(argv)
    from PIL import Image

    known = env_ids()
    unknown = sorted(set(args.ids) - set(known))
    if unknown:
        parser.error(f"unknown env id(s) {unknown}; registered: {known}")
    args.out.mkdir(parents=True, exist_ok=True)
    for env_id in args.ids or known:
        frame = render(env_id, args.steps)
        path = args.out / picture_name(env_id)
        # A 256-colour palette keeps each PNG near 20 KiB (the scenes are smooth greys).
        Image.fromarray(frame).quantize(256).save(path, optimize=True)
        print(f"{env_id}: {path} ({path.stat().st_size // 1024} KiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
