"""The one small interface every baseline implements."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from multilift.envs.models.reference import Reference

#: What a controller measures: the keys of ``env.unwrapped.physical_state()`` (SI,
#: world frame), after the scenario's noise, rate and latency (README.md, "Scenarios";
#: :meth:`multilift.envs.sim.simulation.CableSimulation.physical_state` lists the keys).
Measurement = Mapping[str, NDArray[np.float64]]


class BatchedInputs(NamedTuple):
    """A controller's inputs, every array with a leading batch axis (N, ...).

    Attributes:
        batched: Whether the caller passed a batch (else N = 1 was added and the
            command's batch axis is dropped again by :meth:`unbatch`).
        measurement: The measured arrays the controller reads, (N, *tail), SI.
        pos: Reference coordinates (N, k).
        vel: Their rates (N, k).
        acc: Their accelerations (N, k); None unless requested.
    """

    batched: bool
    measurement: dict[str, NDArray[np.float64]]
    pos: NDArray[np.float64]
    vel: NDArray[np.float64]
    acc: NDArray[np.float64] | None

    @property
    def size(self) -> int:
        """The number of copies N."""
        return self.pos.shape[0]

    def unbatch(self, command: NDArray[np.float64]) -> NDArray[np.float64]:
        """The command (N, ...) as the caller's shape: unchanged if batched, else row 0."""
        return command if self.batched else command[0]


def batch_measurement(
    measurement: Measurement, tails: Mapping[str, tuple[int, ...]]
) -> tuple[bool, dict[str, NDArray[np.float64]]]:
    """Check a (possibly batched) measurement and give its arrays a batch axis (N, ...).

    The batch is set by the first key of ``tails``: its array is either exactly its
    tail shape (one copy, N = 1 is added) or (N, *tail) (N copies). Every other array
    must then be (N, *tail) too. Extra measurement keys are ignored.

    Args:
        measurement: The measured arrays (SI, world frame).
        tails: The keys the controller reads and their per-copy shapes, e.g.
            ``{"quad_pos": (3, 3), "load_pos": (3,)}``.

    Returns:
        Whether the measurement was batched, and the arrays (N, *tail).

    Raises:
        ValueError: naming the field whose shape does not fit the batch.
    """
    first, first_tail = next(iter(tails.items()))
    shape = np.shape(measurement[first])
    if shape[-len(first_tail):] != first_tail or len(shape) - len(first_tail) not in (0, 1):
        raise ValueError(
            f"measurement {first} must have shape {first_tail} or (N, "
            f"{', '.join(map(str, first_tail))}), got {shape}"
        )
    lead = shape[: len(shape) - len(first_tail)]
    batched = len(lead) == 1
    arrays = {}
    for key, tail in tails.items():
        arr = np.asarray(measurement[key], dtype=float)
        if arr.shape != lead + tail:
            batch_note = f" (batch of N = {lead[0]} set by {first})" if batched else ""
            raise ValueError(
                f"measurement {key} must have shape {lead + tail}{batch_note}, got {arr.shape}"
            )
        arrays[key] = arr if batched else arr[None]
    return batched, arrays


def batch_inputs(
    measurement: Measurement,
    tails: Mapping[str, tuple[int, ...]],
    reference: Reference,
    width: int,
    reference_groups: tuple[tuple[str, ...], ...] = (("pos",), ("vel",), ("acc",)),
) -> BatchedInputs:
    """Check a (possibly batched) measurement and reference; give them a batch axis.

    The measurement as in :func:`batch_measurement`; the reference's pos, vel and acc
    must then be (N, width) (or (width,) for one copy).

    Args:
        measurement: The measured arrays (SI, world frame).
        tails: The keys the controller reads and their per-copy shapes, e.g.
            ``{"quad_pos": (3, 3), "load_pos": (3,)}``.
        reference: The reference sample; ``time`` is not read.
        width: Number of controlled coordinates k.
        reference_groups: Reference fields to read (pos and vel at least), in groups
            checked together (one error names a group).

    Raises:
        ValueError: naming the field whose shape does not fit the batch.
    """
    batched, arrays = batch_measurement(measurement, tails)
    first = next(iter(tails))
    n = next(iter(arrays.values())).shape[0]
    lead = (n,) if batched else ()
    ref = {}
    for group in reference_groups:
        values = [np.asarray(getattr(reference, name), dtype=float) for name in group]
        if any(v.shape != lead + (width,) for v in values):
            batch_note = f" (batch of N = {n} set by {first})" if batched else ""
            raise ValueError(
                f"reference {' and '.join(group)} must have shape {lead + (width,)}"
                f"{batch_note}, got {' and '.join(str(v.shape) for v in values)}"
            )
        for name, v in zip(group, values, strict=True):
            ref[name] = v if batched else v[None]
    return BatchedInputs(batched, arrays, ref["pos"], ref["vel"], ref.get("acc"))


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
        """Return the physical action, shape (n_quadrotors, 3).

        Batched: every measured array (N, ...) and the reference's pos, vel and acc
        (N, k) give the actions of the N copies, (N, n_quadrotors, 3); see
        :func:`batch_inputs`.
        """
