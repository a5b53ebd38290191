"""The one small interface every baseline implements."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from multilift.envs.models.reference import Reference

#: What a controller measures: the keys of ``env.unwrapped.physical_state()`` (SI,
#: world frame), after the scenario's noise, rate and latency; see DESIGN.md.
Measurement = Mapping[str, NDArray[np.float64]]


class Controller(ABC):
    """A baseline controller.

    Constructed from the nominal model and gains (from config); it never sees the
    simulator. ``compute`` maps a measured state and a reference to a physical action,
    one row per quadrotor, at the level named by ``action_level``:
    ``thrust_vector`` (N), ``acceleration`` (m/s^2) or ``velocity`` (m/s).
    """

    #: One of ``thrust_vector``, ``acceleration``, ``velocity``.
    action_level: str

    def reset(self) -> None:  # noqa: B027 - stateless controllers keep the default
        """Forget any internal state (integrators, filters) before an episode."""

    @abstractmethod
    def compute(self, measurement: Measurement, reference: Reference) -> NDArray[np.float64]:
        """Return the physical action, shape (n_quadrotors, 3)."""
