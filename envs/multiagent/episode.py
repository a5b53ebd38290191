"""PettingZoo's ``max_cycles``: the episode length in control periods, as the env's own.

The single env truncates when its clock reaches the task's duration (``info["termination"]
== "time_limit"``), in the single env, the batch and both PettingZoo forms alike. So
``max_cycles`` is turned into that duration, ``max_cycles`` control periods, before the env
is built, rather than counted by a wrapper that the batch's autoreset would not see.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from multilift.configs.formation_schema import load_formation_config
from multilift.envs.core.scenario import load_scenario
from multilift.envs.core.system_spec import get_spec


def check_max_cycles(max_cycles: Any) -> int:
    """``max_cycles`` as an int >= 1, or a ``ValueError`` naming the field."""
    if (isinstance(max_cycles, (bool, np.bool_))
            or not isinstance(max_cycles, (int, np.integer)) or max_cycles < 1):
        raise ValueError(f"max_cycles={max_cycles!r} must be an int >= 1 (control periods "
                         "per episode)")
    return int(max_cycles)


def with_max_cycles(system: str, env_kwargs: dict[str, Any],
                    max_cycles: int | None) -> dict[str, Any]:
    """The env's keyword arguments with the episode cut to ``max_cycles`` control periods.

    Args:
        system: The single env's system (``acts``, ``flycrane``, ``fpr``, ``cableteam``,
            ``formation``).
        env_kwargs: Its keyword arguments (``scenario``, ``config``, ``control_rate_hz``).
        max_cycles: Control periods per episode; ``None`` keeps the scenario's duration.

    Returns:
        A new dict: the scenario (cable teams, FPR) or the config (formation) resolved, its
        ``task.duration_s`` set to ``max_cycles`` periods of the control rate in force.
    """
    if max_cycles is None:
        return dict(env_kwargs)
    cycles = check_max_cycles(max_cycles)
    kwargs = dict(env_kwargs)
    rate = kwargs.get("control_rate_hz")
    if get_spec(system).scenarios_are_configs:  # a formation's scenario is its config
        config = load_formation_config(kwargs.get("config"), kwargs.pop("scenario", None))
        duration = cycles / float(rate if rate is not None else config.control_rate_hz)
        kwargs["config"] = config.model_copy(
            update={"task": config.task.model_copy(update={"duration_s": duration})})
        return kwargs
    scenario = load_scenario(kwargs.get("scenario"), system)
    duration = cycles / float(rate if rate is not None else scenario.control_rate_hz)
    kwargs["scenario"] = scenario.model_copy(
        update={"task": scenario.task.model_copy(update={"duration_s": duration})})
    return kwargs
