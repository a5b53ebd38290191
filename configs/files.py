"""Reading config files: YAML files, shipped configs, overrides and field errors.

YAML from a path or shipped with the package, overrides merged into it, and pydantic
errors as ``ValueError``s naming the field.

A leaf like the schemas that use it: it imports nothing of multilift.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError


def deep_merge(base: dict[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` updated by ``update``, nested mappings merged key by key (copies)."""
    out = copy.deepcopy(base)
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping from a file path.

    Raises:
        ValueError: for a missing or unreadable file, invalid YAML or no mapping, naming
            the file.
    """
    try:
        with open(path, encoding="utf-8") as fh:
            data = yaml.safe_load(fh)
    except OSError as err:
        raise ValueError(f"config file {path}: {err.strerror or err}") from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ValueError(f"config file {path} is not valid YAML{where}: "
                         f"{getattr(err, 'problem', None) or err}") from None
    if not isinstance(data, dict):
        raise ValueError(f"config file {path} must hold a mapping")
    return data


def packaged_config(name: str) -> dict[str, Any]:
    """Read a config shipped with the package (``configs/<name>.yaml``) as a dict."""
    ref = resources.files("multilift.configs").joinpath(f"{name}.yaml")
    if not ref.is_file():
        raise ValueError(f"no shipped config named {name!r}")
    data = yaml.safe_load(ref.read_text(encoding="utf-8"))
    assert isinstance(data, dict)
    return data


def validation_error_to_value_error(err: ValidationError, what: str) -> ValueError:
    """Turn a pydantic error into a ``ValueError`` naming each offending field."""
    parts = []
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"])
        msg = e["msg"].removeprefix("Value error, ")
        parts.append(f"{loc}: {msg}" if loc else msg)
    return ValueError(f"invalid {what}: " + "; ".join(parts))
