"""The observation's named layout: one table of entries, and what is built from it.

A system env's observation (written by the step kernel,
:func:`~multilift.envs.core.kernel_rows.observe`) is a table of named entries, each with
its size, scale, bound (after scaling), unit and owner. From that one table come the
Box bounds and the kernel's scale (:meth:`ObservationLayout.scaling`), the text table of
an env's observation (:meth:`ObservationLayout.describe`, an env's
``describe_observation()``), the multi-agent local views (entries selected by name and
owner: :class:`~multilift.envs.multiagent.observations.LocalObservation`) and the record
a training run keeps (:func:`layout_record`), so that ``bench --policy`` refuses a policy
trained on another layout by the entry that differs (:func:`first_difference`).

Owners: ``load`` entries (the load's, or the team's reference) are in every agent's local
view; ``quadrotor`` entries hold one equal block per quadrotor, agent i's in its view;
``team`` entries (the capacity margin, every cable's tension) are in the global state only.

A system's own part of the table is its controller coordinates
(:class:`CoordinateBlock`: the load's first, then a block per quadrotor); the entries of
the cable-team observation (:func:`cable_team_layout`) follow from them, sized from n.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from multilift.envs.core.arguments import check_weights

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Who an entry belongs to, for the multi-agent views.
OWNERS = ("load", "quadrotor", "team")
#: Observation scale of position errors (1/m): 10 maps 10 cm to 1.
POSITION_ERROR_SCALE = 10.0
#: Where rates saturate in the observation (m/s for speeds, rad/s for angle rates): a
#: team at its reference flies well below 2 m/s and swings its cables well below
#: 2 rad/s, and the tracking-error termination ends an episode long before 10.
RATE_BOUND = 10.0
#: Where reference accelerations saturate (m/s^2, rad/s^2): 3 g, past the 8 m/s^2
#: of the dynamic-limit experiment's steepest reference.
ACCELERATION_BOUND = 30.0


@dataclass(frozen=True)
class CoordinateBlock:
    """Controller coordinates of one kind, as the observation names them.

    Attributes:
        name: The coordinates' name (``load_position``, ``cable_angles``).
        width: How many: in all for the load, per quadrotor for a ``quadrotor`` block.
        unit: ``m`` (positions) or ``rad`` (angles, wrapped in errors).
        owner: ``load`` or ``quadrotor``.
    """

    name: str
    width: int
    unit: str
    owner: str = "load"


@dataclass(frozen=True)
class ObservationEntry:
    """One named entry of an observation.

    Attributes:
        name: Unique in its layout.
        size: Number of values (n blocks of ``size / n`` for a ``quadrotor`` entry).
        scale: Factor applied to the physical value (unit ``unit``).
        bound: The scaled value is clipped to [-bound, bound] (inf: unbounded).
        unit: SI unit of the physical value.
        owner: One of :data:`OWNERS`.
        description: What it is, for the docstring table.
        relative_to: In a local view, the agent's own block of this entry is subtracted
            (the entry's bound there is the sum of both bounds); empty for none.
    """

    name: str
    size: int
    scale: float
    bound: float
    unit: str
    owner: str
    description: str
    relative_to: str = ""


class ObservationLayout:
    """The entries of an observation, in order, for a team of n quadrotors.

    Args:
        entries: The table.
        n: Quadrotors (``quadrotor`` entries hold n equal blocks).

    Raises:
        ValueError: A name repeats, an owner is unknown, a ``quadrotor`` entry's size is
            not a multiple of n, or ``relative_to`` names no ``quadrotor`` entry of the
            same block size.
    """

    def __init__(self, entries: Sequence[ObservationEntry], n: int) -> None:
        self.entries, self.n = tuple(entries), int(n)
        names = [entry.name for entry in self.entries]
        if len(set(names)) != len(names):
            raise ValueError(f"observation entries repeat a name: {names}")
        self._offsets: dict[str, int] = {}
        offset = 0
        for entry in self.entries:
            if entry.owner not in OWNERS:
                raise ValueError(f"observation entry {entry.name}: owner={entry.owner!r} must "
                                 f"be one of {OWNERS}")
            if entry.owner == "quadrotor" and entry.size % self.n:
                raise ValueError(f"observation entry {entry.name}: size {entry.size} is not "
                                 f"{self.n} equal quadrotor blocks")
            self._offsets[entry.name] = offset
            offset += entry.size
        self.size = offset
        self._by_name = {entry.name: entry for entry in self.entries}
        for entry in self.entries:
            base = self._by_name.get(entry.relative_to)
            if entry.relative_to and (base is None or base.owner != "quadrotor"
                                      or base.size // self.n != entry.size):
                raise ValueError(f"observation entry {entry.name}: relative_to="
                                 f"{entry.relative_to!r} must name a quadrotor entry with "
                                 f"blocks of {entry.size}")

    def __contains__(self, name: object) -> bool:
        """Whether an entry of that name is in the layout."""
        return name in self._by_name

    def entry(self, name: str) -> ObservationEntry:
        """The entry ``name`` (ValueError listing the names if there is none)."""
        if name not in self._by_name:
            raise ValueError(f"no observation entry {name!r}; entries: {list(self._by_name)}")
        return self._by_name[name]

    def indices(self, name: str, agent: int | None = None) -> IntArray:
        """Positions of entry ``name`` in the observation; of agent ``agent``'s block only.

        Raises:
            ValueError: No such entry, or ``agent`` given for an entry that is not a
                ``quadrotor`` one.
        """
        entry, start = self.entry(name), self._offsets[name]
        if agent is None:
            return np.arange(start, start + entry.size, dtype=np.int64)
        if entry.owner != "quadrotor":
            raise ValueError(f"observation entry {name} belongs to the {entry.owner}, not to "
                             "one quadrotor")
        width = entry.size // self.n
        return np.arange(start + width * agent, start + width * (agent + 1), dtype=np.int64)

    def scaling(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Per-value scale and bounds (low, high, after scaling), float64, of the table."""
        scale = np.concatenate([np.full(e.size, e.scale) for e in self.entries])
        high = np.concatenate([np.full(e.size, e.bound) for e in self.entries])
        return scale, -high, high

    def rescaled(self, scales: Mapping[str, float] | None) -> ObservationLayout:
        """The same table with the scales of some entries replaced, their bounds kept.

        An entry's bound stays the same physical value (it is rescaled with the entry), so
        only the numbers the policy sees change: ``{"cable_angle_error": 10.0}`` maps 0.1
        rad to 1 instead of 0.1.

        Args:
            scales: Entry name to its new scale (1/unit, finite, > 0); ``None`` or empty:
                this layout unchanged.

        Raises:
            ValueError: An unknown entry or a scale that is not a finite number > 0,
                naming it (as ``observation_scale``).
        """
        if not scales:
            return self
        given = check_weights(scales, {e.name: e.scale for e in self.entries},
                              "observation_scale", allow_zero=False)
        entries = [replace(e, scale=given[e.name], bound=e.bound * given[e.name] / e.scale)
                   for e in self.entries]
        return ObservationLayout(entries, self.n)

    def record(self) -> list[dict[str, Any]]:
        """The layout as JSON-able data: each entry's name, offset, size, owner, unit, scale."""
        return [{"name": e.name, "offset": self._offsets[e.name], "size": e.size,
                 "owner": e.owner, "unit": e.unit, "scale": e.scale} for e in self.entries]

    def describe(self) -> str:
        """The layout as a text table (offset, size, name, owner, unit, scale, bound)."""
        rows = [("offset", "size", "name", "owner", "unit", "scale", "bound", "what")]
        for e in self.entries:
            rows.append((str(self._offsets[e.name]), str(e.size), e.name, e.owner, e.unit,
                         f"{e.scale:.4g}", "inf" if np.isinf(e.bound) else f"{e.bound:.4g}",
                         e.description))
        widths = [max(len(row[c]) for row in rows) for c in range(len(rows[0]) - 1)]
        lines = ["  ".join(cell.rjust(w) if c < 2 else cell.ljust(w)
                           for c, (cell, w) in enumerate(zip(row, widths, strict=False)))
                 + "  " + row[-1] for row in rows]
        return "\n".join(line.rstrip() for line in lines) + f"\n({self.size} float32 values)"


def cable_team_layout(coordinates: Sequence[CoordinateBlock], config: Any, axes: bool,
                      max_error: float, reach: float, integral: bool = False,
                      capacity_margin: bool = False) -> ObservationLayout:
    """The table of a cable team's (or the FPR's) observation, sized from n and m.

    For each kind of controller coordinates: the error (reference minus measured, angles
    wrapped), the rate error and the reference acceleration; then the quadrotors'
    positions relative to the load (over ``reach``, m), their velocities, the load's
    velocity, with ``axes`` their thrust axes, with ``integral`` the low-passed load
    position error and with ``capacity_margin`` gamma and the m cable tensions, over
    the quadrotor's maximum thrust f_bar.

    Every entry is bounded: errors by twice the termination distance (or pi), rates by
    :data:`RATE_BOUND`, reference accelerations by :data:`ACCELERATION_BOUND`, relative
    positions by 1.5 reaches, gamma and the tensions by n f_bar (the whole team's
    thrust); beyond its bound a value saturates.

    Args:
        coordinates: The system's coordinates, load first (:class:`CoordinateBlock`).
        config: The system config (``n_quadrotors``, ``cables``, ``quadrotor.max_thrust``).
        axes: Quadrotors have an attitude (observed as thrust axes).
        max_error: Termination distance (m): position errors are bounded by twice it.
        reach: Longest distance from the load's centre to a quadrotor (m).
        integral: Observe the low-passed load position error.
        capacity_margin: Observe gamma and the cable tensions.
    """
    n = config.n_quadrotors
    pos_bound = 2.0 * max_error * POSITION_ERROR_SCALE
    entries = []
    for what, suffix, unit in (("error", "_error", ""), ("rate error", "_rate_error", "/s"),
                               ("reference acceleration", "_reference_acceleration", "/s^2")):
        for block in coordinates:
            size = block.width * (n if block.owner == "quadrotor" else 1)
            angle = block.unit == "rad"
            scale, bound = {
                "error": (1.0, np.pi) if angle else (POSITION_ERROR_SCALE, pos_bound),
                "rate error": (1.0, RATE_BOUND),
                "reference acceleration": (1.0, ACCELERATION_BOUND)}[what]
            note = " (wrapped)" if angle and what == "error" else ""
            entries.append(ObservationEntry(block.name + suffix, size, scale, bound,
                                            block.unit + unit, block.owner,
                                            f"{block.name.replace('_', ' ')} {what}{note}"))
    entries += [
        ObservationEntry("quad_position", 3 * n, 1.0 / reach, 1.5, "m", "quadrotor",
                         "quadrotor position relative to the load, over the reach"),
        ObservationEntry("quad_velocity", 3 * n, 1.0, RATE_BOUND, "m/s", "quadrotor",
                         "quadrotor velocity"),
        ObservationEntry("load_velocity", 3, 1.0, RATE_BOUND, "m/s", "load",
                         "load velocity (local views: relative to the agent's)",
                         relative_to="quad_velocity"),
    ]
    if axes:
        entries.append(ObservationEntry("thrust_axis", 3 * n, 1.0, 1.0, "1", "quadrotor",
                                        "quadrotor thrust axis (unit vector)"))
    if integral:
        entries.append(ObservationEntry("position_error_integral", 3, POSITION_ERROR_SCALE,
                                        pos_bound, "m", "load",
                                        "low-passed load position error"))
    if capacity_margin:
        f_bar = float(config.quadrotor.max_thrust)
        entries += [
            ObservationEntry("capacity_margin", 1, 1.0 / f_bar, float(n), "N", "team",
                             "capacity margin gamma, over f_bar"),
            ObservationEntry("cable_tension", len(config.cables), 1.0 / f_bar, float(n), "N",
                             "team", "true cable tensions, over f_bar"),
        ]
    return ObservationLayout(entries, n)


def layout_record(env: Any) -> list[dict[str, Any]] | None:
    """The JSON-able layout of an env's observation (:meth:`ObservationLayout.record`).

    ``None`` for an env without a named layout (the bearing formation).
    """
    get = getattr(getattr(env, "unwrapped", env), "observation_layout", None)
    return None if get is None else get().record()


def env_layout_record(env_id: str, env_kwargs: Mapping[str, Any]) -> list[dict[str, Any]] | None:
    """:func:`layout_record` of the env ``gymnasium.make(env_id, **env_kwargs)``."""
    import gymnasium as gym

    env = gym.make(env_id, **env_kwargs)
    try:
        return layout_record(env)
    finally:
        env.close()


def first_difference(recorded: Sequence[Mapping[str, Any]],
                     ours: Sequence[Mapping[str, Any]]) -> str | None:
    """The first entry where two layout records differ, said; or None.

    Entries differ by name, offset or size, or by scale where both records have one (run
    records written before the scale was recorded have none).
    """
    def said(entry: Mapping[str, Any] | None) -> str:
        if entry is None:
            return "nothing"
        return f"{entry['name']!r} ({entry['size']} values at {entry['offset']})"

    for j in range(max(len(recorded), len(ours))):
        a = recorded[j] if j < len(recorded) else None
        b = ours[j] if j < len(ours) else None
        keys = ("name", "offset", "size")
        if a is None or b is None or any(a.get(k) != b.get(k) for k in keys):
            return f"entry {j}: the policy's {said(a)}, the env's {said(b)}"
        if "scale" in a and "scale" in b and not np.isclose(a["scale"], b["scale"]):
            return (f"entry {j}: {a['name']!r} scaled by {a['scale']:.4g} for the policy, "
                    f"by {b['scale']:.4g} in the env (observation_scale)")
    return None
