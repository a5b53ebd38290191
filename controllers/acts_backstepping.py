"""Backstepping outer loop of the ACTS on its inverse dynamic model (Erskine et al. 2018).

Paper, "Backstepping Controller": the outer loop chooses the thrust vectors

    f^d = D (Xdd_d + k_D e_dot + k_P e) + G_total,    e = X_d - X,

with D and G_total from :meth:`multilift.envs.models.acts.ACTSModel.dynamics_terms`
evaluated at the measured state; the onboard attitude loop of each quadrotor (inner
loop, yaw held at 0) turns f_i^d into an orientation and a collective thrust. On the
nominal model each coordinate's error obeys e'' + k_D e' + k_P e = 0.

The gains' defaults live only in ``configs/controllers/acts_backstepping.yaml``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from importlib import resources
from typing import Annotated, Any

import numpy as np
import yaml
from numpy.typing import NDArray
from pydantic import AfterValidator, BeforeValidator, PositiveFloat, ValidationError

from multilift.configs.files import validation_error_to_value_error
from multilift.configs.strict_model import StrictModel
from multilift.controllers.base import Controller, Measurement, batch_inputs
from multilift.envs.models.acts import ACTSModel, state_error
from multilift.envs.models.reference import Reference

#: Gain blocks and their sizes: the load position x_p and the cable angles C.
GAIN_BLOCKS = {"position": 3, "angles": 6}
_N_STATE = sum(GAIN_BLOCKS.values())
_GAINS_FILE = "controllers/acts_backstepping.yaml"
#: Measurement keys the controller reads and their per-copy shapes.
MEASURED = {"quad_pos": (3, 3), "quad_vel": (3, 3), "load_pos": (3,), "load_vel": (3,)}


def _expand_block(value: Any, block: str) -> Any:
    """A scalar gain for ``block`` repeated over its coordinates, or the given sequence."""
    size = GAIN_BLOCKS[block]
    if isinstance(value, (int, float)):
        return (value,) * size
    if isinstance(value, Sequence) and len(value) != size:
        raise ValueError(f"block {block!r} needs 1 or {size} gains, got {len(value)}")
    return tuple(value)


def _expand_gains(value: Any) -> Any:
    """Normalise a gain spec (scalar, 9 values, or per-block mapping) to 9 values."""
    if isinstance(value, (int, float)):
        return (value,) * _N_STATE
    if isinstance(value, Mapping):
        if set(value) != set(GAIN_BLOCKS):
            raise ValueError(
                f"gain blocks must be exactly {sorted(GAIN_BLOCKS)}, got {sorted(value)}"
            )
        return sum((_expand_block(value[b], b) for b in GAIN_BLOCKS), ())
    return value


def _nine_gains(value: tuple[float, ...]) -> tuple[float, ...]:
    if len(value) != _N_STATE:
        raise ValueError(f"needs {_N_STATE} gains (3 position, 6 cable angles), got {len(value)}")
    return value


GainVector = Annotated[
    tuple[PositiveFloat, ...], BeforeValidator(_expand_gains), AfterValidator(_nine_gains)
]


class BacksteppingGains(StrictModel):
    """Outer-loop gains, one per coordinate of X = [x_p, phi_1, theta_1, ..., theta_3].

    Each field accepts a scalar, 9 values, or ``{"position": ..., "angles": ...}`` with a
    scalar or 3 (position) / 6 (angles) values per block.

    Attributes:
        k_p: Proportional gains k_P (9,), 1/s^2.
        k_d: Derivative gains k_D (9,), 1/s.
    """

    k_p: GainVector
    k_d: GainVector


def _merge(base: Mapping[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    """Merge ``update`` over ``base``; per-block gain mappings merge key by key."""
    out = dict(base)
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = {**out[key], **value}
        else:
            out[key] = value
    return out


def default_gains() -> dict[str, Any]:
    """The shipped gains, read from ``configs/controllers/acts_backstepping.yaml``."""
    ref = resources.files("multilift.configs").joinpath(_GAINS_FILE)
    return yaml.safe_load(ref.read_text(encoding="utf-8"))


class ACTSBackstepping(Controller):
    """Backstepping on the ACTS inverse dynamic model; outputs thrust vectors (3, 3), N.

    ``compute`` also takes N copies at once (arrays with a leading batch axis) and
    returns (N, 3, 3); see :meth:`compute`.

    Args:
        model: The nominal model the controller believes (may differ from the simulator).
        gains: The outer-loop gains.
    """

    action_level = "thrust_vector"

    def __init__(self, model: ACTSModel, gains: BacksteppingGains) -> None:
        self.model = model
        self.gains = gains
        self._k_p = np.array(gains.k_p)
        self._k_d = np.array(gains.k_d)

    @classmethod
    def from_config(
        cls, model: ACTSModel, gains: Mapping[str, Any] | None = None
    ) -> ACTSBackstepping:
        """Build with the shipped gains, with ``gains`` merged over them.

        Args:
            model: The nominal model.
            gains: Overrides, e.g. ``{"k_p": 20.0}`` or ``{"k_d": {"angles": 12.0}}``.

        Raises:
            ValueError: naming each unknown or invalid field.
        """
        try:
            parsed = BacksteppingGains.model_validate(_merge(default_gains(), gains or {}))
        except ValidationError as err:
            raise validation_error_to_value_error(err, "backstepping gains") from None
        return cls(model, parsed)

    def compute(self, measurement: Measurement, reference: Reference) -> NDArray[np.float64]:
        """Thrust vectors f_i^d (3, 3), N, world frame, from the measured state.

        Batched over N copies: every measured array with a leading axis N and the
        reference's pos, vel and acc (N, 9) give (N, 3, 3); one copy is the batch N = 1.

        Args:
            measurement: ``quad_pos`` (3, 3) m, ``quad_vel`` (3, 3) m/s, ``load_pos`` (3,)
                m, ``load_vel`` (3,) m/s, world frame (each with a leading N if batched).
            reference: Desired X (9,) or (N, 9), m and rad, with its rates (m/s, rad/s)
                and accelerations (m/s^2, rad/s^2).

        Raises:
            ValueError: on a missing measurement, wrong shapes (naming the field), or a
                singular configuration (naming the copy when batched).
        """
        inputs = self._inputs(measurement, reference)
        X, X_dot, X_ddot = self._commanded(inputs)
        return inputs.unbatch(self.model.inverse_dynamics(X, X_dot, X_ddot))

    def _inputs(self, measurement: Measurement, reference: Reference) -> Any:
        missing = set(MEASURED) - set(measurement)
        if missing:
            raise ValueError(f"measurement lacks {sorted(missing)}")
        return batch_inputs(measurement, MEASURED, reference, _N_STATE,
                            reference_groups=(("vel", "acc"), ("pos",)))

    def _commanded(self, inputs: Any) -> tuple[NDArray[np.float64], ...]:
        m = inputs.measurement
        X, X_dot = self.model.state_from_positions(
            m["quad_pos"], m["quad_vel"], m["load_pos"], m["load_vel"]
        )
        e = state_error(inputs.pos, X)
        # Paper, Backstepping Controller: f^d = D (Xdd_d + k_D e_dot + k_P e) + G.
        return X, X_dot, inputs.acc + self._k_d * (inputs.vel - X_dot) + self._k_p * e

    def commanded(self, measurement: Measurement, reference: Reference
                  ) -> tuple[NDArray[np.float64], ...]:
        """The measured state and the acceleration the outer loop asks (one copy).

        Returns:
            ``(X, X_dot, X_ddot)``, each (9,): the measured coordinates (m, rad), their
            rates and ``Xdd_d + k_D e_dot + k_P e`` (m/s^2, rad/s^2), from which
            :meth:`compute` takes its thrusts.

        Raises:
            ValueError: as :meth:`compute`.
        """
        X, X_dot, X_ddot = self._commanded(self._inputs(measurement, reference))
        return X[0], X_dot[0], X_ddot[0]
