"""Why an episode ended, as a name and as a documented integer code.

Every env says why an episode ended in ``info["termination"]`` (a name, ``None`` while it
goes on) and in ``info["termination_code"]`` (an int, for libraries that batch ``info``
into tensors: TorchRL, BenchMARL, RLlib). The codes are fixed: a new reason takes a new
code, never an old one.
"""

from __future__ import annotations

#: ``info["termination_code"]`` of each ``info["termination"]``.
TERMINATION_CODES: dict[str | None, int] = {
    None: 0,  # the episode goes on
    "time_limit": 1,  # the task's duration reached (truncated)
    "diverged": 2,  # the state is no longer finite
    "slack": 3,  # retired: the analytic backend ended on a slack cable before v1
    "crash:quad_quad": 4,  # two quadrotors touch
    "crash:quad_ground": 5,  # a quadrotor touches the ground
    "crash:load_ground": 6,  # the load touches the ground
    "tracking_error": 7,  # the load (or formation) too far from its reference
    "crash:quad_obstacle": 8,  # a quadrotor touches an obstacle (bearing formations)
    # One agent of a multi-agent env ends while its team goes on
    # (``info["agent_termination_code"]``):
    "agent:motor_lost": 9,  # its motors fail (a scenario's motor fault to zero thrust)
}
#: The reason of each code (the inverse of :data:`TERMINATION_CODES`).
TERMINATION_REASONS: dict[int, str | None] = {v: k for k, v in TERMINATION_CODES.items()}


def termination_code(reason: str | None) -> int:
    """The integer code of a termination reason (:data:`TERMINATION_CODES`).

    Raises:
        ValueError: for a reason without a code.
    """
    try:
        return TERMINATION_CODES[reason]
    except KeyError:
        raise ValueError(f"termination reason {reason!r} has no code; known: "
                         f"{sorted(str(k) for k in TERMINATION_CODES)}") from None
