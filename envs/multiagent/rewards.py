"""Per-agent rewards: the team's reward, optionally mixed with a local effort term.

    r_i = (1 - beta) r_team + beta k_i,    k_i = exp(-|a_i|^2 / w_a) (0 on a crash),

with a_i agent i's normalised action clipped to [-1, 1], w_a the env's effort width
(``reward_widths["effort"]``) and beta = ``reward_mix`` in [0, 1]. Both terms lie in
[0, 1] and vanish only on a crash, so staying in flight always pays more; beta = 0 (the
default) gives every agent exactly the team reward.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray


def check_reward_mix(value: Any) -> float:
    """``reward_mix`` as a float in [0, 1].

    Raises:
        ValueError: for anything else.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            0.0 <= value <= 1.0):
        raise ValueError(f"reward_mix={value!r} must be a number in [0, 1]")
    return float(value)


def agent_rewards(team: NDArray[np.float64], actions: NDArray[np.float64],
                  crashed: NDArray[np.bool_], mix: float,
                  effort_width: float) -> NDArray[np.float64]:
    """Rewards (N, n) of the agents of N teams.

    Args:
        team: Team rewards (N,).
        actions: Normalised actions (N, n, width).
        crashed: Whether each team crashed this step (N,).
        mix: beta of the module docstring.
        effort_width: w_a, the effort kernel's width.
    """
    n = actions.shape[1]
    shared = np.repeat(np.asarray(team, dtype=float)[:, None], n, axis=1)
    if mix == 0.0:
        return shared
    a = np.clip(actions, -1.0, 1.0)
    local = np.exp(-np.sum(a * a, axis=-1) / effort_width) * ~np.asarray(crashed)[:, None]
    return (1.0 - mix) * shared + mix * local
