"""Arrays a simulation shares with the step kernel: handing them over by name.

A simulation (MuJoCo's :class:`~multilift.envs.sim.simulation.CableSimulation`, the
analytic :class:`~multilift.envs.analytic.simulation.AnalyticSimulation`) holds the
per-copy arrays that its onboard loops read and write (command, bias force, momentum
observers, saturation flags; the analytic state vector). The step kernel owns one row of
each per copy; a simulation's ``bind_kernel_rows`` moves its arrays into those rows with
:func:`bind_rows`, so the simulation and the compiled step share one memory.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np


def held_rows(owner: Any, attributes: Mapping[str, str]) -> dict[str, np.ndarray]:
    """The arrays ``owner`` holds, by kernel name (``attributes``: kernel name -> attribute)."""
    return {name: getattr(owner, attribute) for name, attribute in attributes.items()}


def bind_rows(owner: Any, attributes: Mapping[str, str], rows: Mapping[str, np.ndarray]) -> None:
    """Copy each array of ``owner`` into its row, then hold the row instead.

    Args:
        owner: The simulation.
        attributes: Kernel name -> the owner's attribute holding that array.
        rows: Kernel name -> the kernel's row for this copy (same shape and dtype).

    Raises:
        ValueError: The rows are not exactly the owner's arrays, or a row's shape or dtype
            differs from the array it replaces.
    """
    if set(rows) != set(attributes):
        raise ValueError(f"kernel rows {sorted(rows)} are not the simulation's "
                         f"{sorted(attributes)}")
    for name, attribute in attributes.items():
        own, row = getattr(owner, attribute), rows[name]
        if row.shape != own.shape or row.dtype != own.dtype:
            raise ValueError(f"kernel row {name} is {row.dtype}{row.shape}, the simulation's "
                             f"{attribute} {own.dtype}{own.shape}")
        row[...] = own
        setattr(owner, attribute, row)
