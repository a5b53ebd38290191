"""Checks of env keyword arguments: each refuses a bad value with the argument's name.

Numbers must be finite reals (not bools, not strings), choices one of the listed strings,
weights a dict of known keys with finite non-negative values.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np


def check_weights(given: Mapping[str, Any] | None, defaults: dict[str, float], name: str,
                      allow_zero: bool) -> dict[str, float]:
    """Merge ``given`` over ``defaults``, checking keys and values (finite, >= 0 or > 0)."""
    if given is not None and not isinstance(given, Mapping):
        raise TypeError(f"{name} must be a dict with keys {list(defaults)}, got {given!r}")
    out = dict(defaults)
    for key, value in (given or {}).items():
        if key not in defaults:
            raise ValueError(f"{name} key {key!r} unknown; allowed {list(defaults)}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(
                value) or value < 0 or (value == 0 and not allow_zero):
            bound = ">= 0" if allow_zero else "> 0"
            raise ValueError(f"{name}[{key!r}]={value!r} must be a finite number {bound}")
        out[key] = float(value)
    return out


def check_number(name: str, value: Any, allow_none: bool = True,
                  positive: bool = True) -> float | None:
    """``value`` as a float: a finite real number (not a bool, not a string), > 0 if asked.

    Raises:
        TypeError: for a value that is not a real number, naming the argument.
        ValueError: for a non-finite or non-positive number, naming the argument.
    """
    if value is None and allow_none:
        return None
    what = "a finite number" + (" > 0" if positive else "") + (" or None" if allow_none else "")
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer,
                                                                      np.floating)):
        raise TypeError(f"{name}={value!r} must be {what}, got {type(value).__name__}")
    if not np.isfinite(value) or (positive and value <= 0):
        raise ValueError(f"{name}={value!r} must be {what}")
    return float(value)


def check_choice(name: str, value: Any, allowed: tuple[str, ...] | list[str],
                  allow_none: bool = False) -> None:
    """Refuse a value that is not one of ``allowed`` (strings), naming the argument."""
    if value is None and allow_none:
        return
    if not isinstance(value, str) or value not in allowed:
        extra = " or None" if allow_none else ""
        raise ValueError(f"{name}={value!r} must be one of {list(allowed)}{extra}")


def check_render_size(value: Any, limit: tuple[int, int]) -> tuple[int, int]:
    """``render_size`` as (height, width): two positive ints within the offscreen buffer."""
    ok = (isinstance(value, (tuple, list)) and len(value) == 2
          and all(isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))
                  for v in value))
    if not ok or not (0 < value[0] <= limit[0] and 0 < value[1] <= limit[1]):
        raise ValueError(f"render_size={value!r} must be (height, width): two ints in "
                         f"1..{limit[0]} and 1..{limit[1]} (the offscreen buffer)")
    return int(value[0]), int(value[1])


def check_bool(name: str, value: Any) -> bool:
    """``value`` as a bool; anything but a real bool is refused, naming the argument."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}={value!r} must be a bool")
    return bool(value)
