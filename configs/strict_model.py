"""The base of every config model: unknown keys, strings for numbers and NaN are errors.

Every config schema (systems, scenarios, controllers' gains, training runs) derives from
:class:`StrictModel`, so a typo in a key or a value is refused with its field named.
"""

from __future__ import annotations

import itertools
import types
import typing
from collections.abc import Mapping
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, model_validator


def _type_error(annotation: Any, value: Any) -> str | None:
    """Why ``value`` does not fit a numeric or boolean ``annotation``, or ``None``.

    ``None`` also for annotations of other kinds: pydantic checks the rest.
    """
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if annotation is bool:
        return None if isinstance(value, (bool, np.bool_)) else "must be true or false"
    if annotation in (int, float):
        if isinstance(value, (bool, np.bool_, str, bytes)):
            return f"must be a number, got {value!r}"
        return None
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        reasons = [_type_error(a, value) for a in args if a is not type(None)]
        return reasons[0] if reasons and all(reasons) else None
    if origin is tuple and isinstance(value, (list, tuple)):
        items = (zip(itertools.repeat(args[0]), value) if len(args) == 2 and args[1] is ...
                 else zip(args, value, strict=False))
        for k, (arg, item) in enumerate(items):
            reason = _type_error(arg, item)
            if reason:
                return f"[{k}] {reason}"
    return None


class StrictModel(BaseModel):
    """Base for configs: unknown keys are errors, models are immutable.

    Numbers are finite numbers (not strings, not bools) and bools are bools (not ``"no"``).
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _strict_scalars(cls, data: Any) -> Any:
        if isinstance(data, Mapping):
            for name, value in data.items():
                field = cls.model_fields.get(name) if isinstance(name, str) else None
                reason = None if field is None else _type_error(field.annotation, value)
                if reason:
                    raise ValueError(f"{name} {reason}")
        return data
