"""Gains of the bearing-formation baselines: their schemas and shipped values.

The values are those of ``configs/controllers/bearing.yaml``.
"""

from __future__ import annotations

from collections.abc import Mapping
from importlib import resources
from typing import Any, Literal, TypeVar

import numpy as np
import yaml
from pydantic import BaseModel, Field, ValidationError

from multilift.configs.files import validation_error_to_value_error
from multilift.configs.strict_model import StrictModel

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


class BearingGradientGains(StrictModel):
    """Gains of the ``bearing-gradient`` baseline, eqs. (a)-(b) (shipped in ``bearing.yaml``).

    For :class:`~multilift.controllers.bearing_gradient.BearingGradient`.

    Attributes:
        gain_velocity: k_v of eq. (a), 1/s (with ranges).
        gain_yaw: k_w of eq. (b), rad/s per unit bearing error.
        use_ranges: Weight the edge terms by 1/d_ij (the gradient) or by 1 (bearing only).
    """

    gain_velocity: float
    gain_yaw: float
    use_ranges: bool = True


class BearingMPCGains(StrictModel):
    """Weights and options of the ``bearing-mpc`` baseline (shipped in ``bearing.yaml``).

    For :class:`~multilift.controllers.bearing_mpc.BearingMPC`.

    Attributes:
        horizon: N_p, steps of the control period.
        q_bearing: Q_beta.
        q_manoeuvre: Q_M, per (m/s)^2.
        q_input: Q_u, per (m/s)^2.
        terminal_weight: Weight of the bearing error at k = N_p.
        centralized: One QP over all agents instead of one per agent.
        qp_form: The centralized QP's form: ``sparse`` (states as variables,
            block-banded, :mod:`multilift.controllers.bearing_sparse_qp`) or ``condensed``
            (inputs only, dense; kept to compare).
        qp_pattern: The condensed QPs' (one agent's, the centralized condensed one):
            ``fixed`` (every soft row kept, OSQP set up once per agent and updated, of
            :mod:`multilift.controllers.bearing_fixed_qp`) or ``dynamic`` (the active rows
            only, OSQP set up anew each step; kept to compare).
        slack_weight: Linear and quadratic penalty of the soft constraints' slack.
        neighbour_radius_m: Agents closer than this get a collision constraint, m.
        fov_margin_deg: The planned cone is this much narrower than the camera's, deg (for
            the linearisation and the noise).
        collision_margin_m: Planned distance between agents beyond ``safety_distance_m``,
            m (the half-spaces are linearised at the present positions).
    """

    horizon: int = Field(ge=1, le=50)
    q_bearing: float = Field(gt=0)
    q_manoeuvre: float = Field(ge=0)
    q_input: float = Field(ge=0)
    terminal_weight: float = Field(gt=0)
    centralized: bool = False
    qp_form: Literal["sparse", "condensed"]
    qp_pattern: Literal["fixed", "dynamic"]
    slack_weight: float = Field(gt=0)
    neighbour_radius_m: float = Field(gt=0)
    fov_margin_deg: float = Field(ge=0, le=30)
    collision_margin_m: float = Field(ge=0, le=1)

    @property
    def fov_margin(self) -> float:
        """``fov_margin_deg`` in rad."""
        return float(np.deg2rad(self.fov_margin_deg))
