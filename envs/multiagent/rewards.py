"""Per-agent rewards: the team's reward, optionally mixed with the agent's own terms.

    r_i = alive_i ((1 - beta) r_team + beta k_i),
    k_i = w_effort exp(-|a_i|^2 / w_a) + w_coordinate exp(-(|e_i| / w_C)^2)
          + w_clearance clip((d_i - 2 r) / (2 r), 0, 1)  (0 on a crash),

with a_i agent i's normalised action clipped to [-1, 1], w_a the env's effort width
(``reward_widths["effort"]``), e_i the error (rad) of agent i's own coordinates (its
cable's angles, its cable pair's alpha, its leg's angle; in a bearing formation its
measured minus its desired bearings, stacked), w_C the env's angle width
(``reward_widths["angle_rad"]``; a formation's ``reward_widths["bearing_coarse"]``), d_i the
distance (m) from agent i's quadrotor to the nearest other one and r the quadrotors'
collision radius (``quadrotor.radius``: two touch at d = 2 r, so the clearance term
falls from 1 at a gap of one diameter to 0 at contact, before the collision that ends
the team's episode), beta = ``reward_mix`` in [0, 1] and the weights
``agent_reward_weights`` (``effort``, ``coordinate``, ``clearance``: non-negative,
summing to 1; the default ``{"effort": 1, "coordinate": 0, "clearance": 0}`` is the
effort kernel alone). alive_i is 0 from the step agent i's quadrotor is lost
(:mod:`~multilift.envs.multiagent.lives`). Both terms lie in [0, 1] and vanish only on a
crash, so staying in flight always pays more; beta = 0 (the default) gives every live
agent exactly the team reward.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: The agent's own reward terms and their default weights.
DEFAULT_AGENT_REWARD_WEIGHTS = {"effort": 1.0, "coordinate": 0.0, "clearance": 0.0}


def check_reward_mix(value: Any) -> float:
    """``reward_mix`` as a float in [0, 1].

    Raises:
        ValueError: for anything else.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            0.0 <= value <= 1.0):
        raise ValueError(f"reward_mix={value!r} must be a number in [0, 1]")
    return float(value)


def check_agent_reward_weights(value: Mapping[str, Any] | None) -> dict[str, float]:
    """``agent_reward_weights`` completed with the defaults; weights >= 0 summing to 1.

    Raises:
        ValueError: for an unknown term, a negative or non-numeric weight, or a sum that
            is not 1.
    """
    weights = dict(DEFAULT_AGENT_REWARD_WEIGHTS)
    if value is None:
        return weights
    unknown = set(value) - set(weights)
    if unknown:
        raise ValueError(f"agent_reward_weights has unknown terms {sorted(unknown)}; terms "
                         f"are {sorted(weights)}")
    for key, w in value.items():
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not w >= 0.0:
            raise ValueError(f"agent_reward_weights[{key!r}]={w!r} must be a number >= 0")
        weights[key] = float(w)
    if abs(sum(weights.values()) - 1.0) > 1e-9:
        raise ValueError(f"agent_reward_weights {weights} must sum to 1 (the agent's own "
                         "reward then lies in [0, 1])")
    return weights


def agent_rewards(team: NDArray[np.float64], actions: NDArray[np.float64],
                  crashed: NDArray[np.bool_], mix: float, effort_width: float,
                  alive: NDArray[np.bool_], weights: Mapping[str, float] | None = None,
                  coordinate_error: NDArray[np.float64] | None = None,
                  angle_width: float = 1.0,
                  clearance: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Rewards (N, n) of the agents of N teams.

    Args:
        team: Team rewards (N,).
        actions: Normalised actions (N, n, width).
        crashed: Whether each team crashed this step (N,).
        mix: beta of the module docstring.
        effort_width: w_a, the effort kernel's width.
        alive: Agents alive after this step (N, n); the others earn 0.
        weights: The agent's own terms' weights (default: the effort alone).
        coordinate_error: Each agent's own coordinate errors (N, n, c), rad; needed when
            ``weights["coordinate"] > 0``.
        angle_width: w_C (rad).
        clearance: Each agent's clearance clip((d_i - 2 r) / (2 r), 0, 1) (N, n); needed
            when ``weights["clearance"] > 0``.
    """
    n = actions.shape[1]
    shared = np.repeat(np.asarray(team, dtype=float)[:, None], n, axis=1)
    if mix > 0.0:
        w = DEFAULT_AGENT_REWARD_WEIGHTS if weights is None else weights
        a = np.clip(actions, -1.0, 1.0)
        local = w["effort"] * np.exp(-np.sum(a * a, axis=-1) / effort_width)
        if w["coordinate"] > 0.0:
            if coordinate_error is None:
                raise ValueError("the coordinate term needs each agent's coordinate errors")
            err2 = np.sum(coordinate_error * coordinate_error, axis=-1)
            local = local + w["coordinate"] * np.exp(-err2 / angle_width ** 2)
        if w["clearance"] > 0.0:
            if clearance is None:
                raise ValueError("the clearance term needs each agent's clearance")
            local = local + w["clearance"] * clearance
        local = local * ~np.asarray(crashed)[:, None]
        shared = (1.0 - mix) * shared + mix * local
    return shared * alive
