"""Frames and the viewer of a simulation, opened on first use and released on close."""

from __future__ import annotations

import os
from typing import Any

import numpy as np


class SceneView:
    """``rgb_array`` frames from the tracking camera, or MuJoCo's passive viewer (``human``).

    Args:
        sim: The :class:`~multilift.envs.sim.simulation.CableSimulation` to show.
        mode: ``rgb_array``, ``human`` or ``None`` (renders nothing).
        size: (height, width) of ``rgb_array`` frames, pixels.
    """

    def __init__(self, sim: Any, mode: str | None, size: tuple[int, int]) -> None:
        self.sim, self.mode, self.size = sim, mode, size
        self._renderer: Any = None
        self._viewer: Any = None

    def render(self) -> np.ndarray | None:
        """A frame (``rgb_array``), or update the viewer (``human``) and return None."""
        if self.mode == "rgb_array":
            if self._renderer is None:
                from multilift.envs.sim.gl import offscreen_renderer

                self._renderer = offscreen_renderer(self.sim.model, *self.size)
            self._renderer.update_scene(self.sim.data, camera="track")
            return self._renderer.render()
        if self.mode == "human":
            if self._viewer is None:
                if not os.environ.get("DISPLAY"):
                    raise RuntimeError("render_mode='human' needs a display; use 'rgb_array'")
                import mujoco.viewer

                self._viewer = mujoco.viewer.launch_passive(self.sim.model, self.sim.data)
            self._viewer.sync()
        return None

    def close(self) -> None:
        """Release the renderer and the viewer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
