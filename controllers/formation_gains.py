"""Gains of the bearing-formation baselines, from ``configs/controllers/bearing.yaml``."""

from __future__ import annotations

from collections.abc import Mapping
from importlib import resources
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from multilift.configs.files import validation_error_to_value_error

GainsT = TypeVar("GainsT", bound=BaseModel)


def shipped_gains(name: str) -> dict[str, Any]:
    """The shipped gains of controller ``name`` (``bearing-gradient``, ``bearing-mpc``)."""
    ref = resources.files("multilift.configs").joinpath("controllers/bearing.yaml")
    return dict(yaml.safe_load(ref.read_text(encoding="utf-8"))[name])


def resolve_gains(name: str, model: type[GainsT],
                  overrides: Mapping[str, Any] | None) -> GainsT:
    """The shipped gains of ``name`` with ``overrides`` on top, validated.

    Raises:
        ValueError: for unknown keys or bad values, naming them.
    """
    data = {**shipped_gains(name), **(overrides or {})}
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise validation_error_to_value_error(err, f"{name} gains") from None
