"""A lossy, delayed broadcast channel between the agents of a team (pure numpy).

Every control period each agent broadcasts a vector (its state); agent i receives
agent j's vector sent ``delay_steps`` periods ago, unless that message is dropped
(probability ``drop_rate``, an independent draw per receiver, sender and period), in
which case i holds the last value it received from j. The drops are drawn by the
caller (an env from its own seeded ``np_random``, a controller from its generator) and
passed in, so the channel itself holds no generator. Batched over N copies: values are
(N, n, width), what the agents hold (N, n receivers, n senders, width).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def check_communication(options: Any) -> dict[str, Any]:
    """Validated communication options: ``neighbours``, ``delay_steps``, ``drop_rate``.

    ``None`` or ``False`` means no communication; ``True`` perfect links.

    Raises:
        TypeError: if ``options`` is not a mapping, bool or None.
        ValueError: naming an unknown key or an invalid value.
    """
    if options is None or options is False:
        return {"neighbours": False, "delay_steps": 0, "drop_rate": 0.0}
    if options is True:
        options = {}
    if not isinstance(options, dict):
        raise TypeError(f"communication={options!r} must be a dict with keys neighbours, "
                        "delay_steps, drop_rate (or None)")
    unknown = set(options) - {"neighbours", "delay_steps", "drop_rate"}
    if unknown:
        raise ValueError(f"communication keys {sorted(unknown)} unknown; allowed "
                         "['delay_steps', 'drop_rate', 'neighbours']")
    neighbours = options.get("neighbours", True)
    delay = options.get("delay_steps", 0)
    drop = options.get("drop_rate", 0.0)
    if not isinstance(neighbours, (bool, np.bool_)):
        raise TypeError(f"communication['neighbours']={neighbours!r} must be a bool")
    if isinstance(delay, bool) or not isinstance(delay, (int, np.integer)) or not (
            0 <= delay <= 10_000):
        raise ValueError(f"communication['delay_steps']={delay!r} must be an int in 0..10000")
    if isinstance(drop, bool) or not isinstance(drop, (int, float)) or not (0.0 <= drop <= 1.0):
        raise ValueError(f"communication['drop_rate']={drop!r} must be a number in [0, 1]")
    return {"neighbours": bool(neighbours), "delay_steps": int(delay), "drop_rate": float(drop)}


class CommunicationChannel:
    """Delayed, lossy all-to-all links of N copies of an n-agent team.

    Args:
        num: Copies N.
        n: Agents per team.
        width: Length of each broadcast vector.
        delay_steps: Periods between sending and receiving (0: the same period).
        drop_rate: Probability that one message (receiver, sender, period) is lost.
    """

    def __init__(self, num: int, n: int, width: int, delay_steps: int = 0,
                 drop_rate: float = 0.0) -> None:
        self.num, self.n, self.width = num, n, width
        self.delay_steps, self.drop_rate = int(delay_steps), float(drop_rate)
        #: Sent values of the last delay_steps + 1 periods, oldest first (N, k + 1, n, w).
        self.history = np.zeros((num, self.delay_steps + 1, n, width))
        #: What each receiver holds of each sender (N, n, n, w); the diagonal is unused.
        self.held = np.zeros((num, n, n, width))

    def reset(self, values: FloatArray, rows: NDArray[np.int64] | None = None) -> None:
        """Start copies ``rows`` (all: ``None``) with every link holding ``values`` (., n, w).

        At reset the agents exchange their states once (a handshake), so every held and
        in-flight value is the start state.
        """
        sel = slice(None) if rows is None else rows
        v = np.asarray(values, dtype=float)
        self.history[sel] = v[:, None]
        self.held[sel] = v[:, None]

    def transmit(self, values: FloatArray, draws: FloatArray | None = None,
                 rows: NDArray[np.int64] | None = None) -> FloatArray:
        """Send ``values`` (., n, w) of copies ``rows`` and deliver the delayed messages.

        Args:
            values: What each agent broadcasts this period.
            draws: Uniform [0, 1) draws (., n, n); a message is lost where its draw is
                below ``drop_rate`` (``None``: nothing is lost).
            rows: The copies that step (``None``: all).

        Returns:
            What the receivers of those copies hold now (., n, n, w).
        """
        sel = slice(None) if rows is None else rows
        hist = self.history[sel]
        hist[:, :-1] = hist[:, 1:].copy()
        hist[:, -1] = values
        sent = hist[:, 0]  # sent delay_steps periods ago
        held = self.held[sel]
        arrived = np.ones(held.shape[:3], dtype=bool) if draws is None else (
            np.asarray(draws) >= self.drop_rate)
        held = np.where(arrived[..., None], sent[:, None, :, :], held)
        self.history[sel], self.held[sel] = hist, held
        return held
