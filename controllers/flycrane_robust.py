"""Robust kinematic controller of the Fly-Crane (Sanalitra et al., eq. (5)).

The outer loop maps the configuration error to reference velocities of the three
quadrotors,

    v_R* = J_hat(q) (K_q e_q + q_dot_d),    K_q = k_q I_9,    e_q = q_d - q,

with q = [p_L, eta_L, alpha] obtained from the measured poses through the nominal
model's inverse kinematics and J_hat its Jacobian. Each quadrotor tracks v_R* onboard
with u = k_R (v_R* - v_R) (6) (the simulator's ``velocity`` action level). The gain k_q
can be tuned by :func:`multilift.controllers.hinf_tuning.tune_hinf_gain` (Theorem 1).

The gain's default lives only in ``configs/controllers/flycrane_robust.yaml``.
"""

from __future__ import annotations

from collections.abc import Mapping
from importlib import resources
from typing import Any

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray
from pydantic import PositiveFloat, ValidationError

from multilift.configs.files import validation_error_to_value_error
from multilift.configs.strict_model import StrictModel
from multilift.controllers.base import (
    Controller,
    Measurement,
    batch_inputs,
    batch_measurement,
)
from multilift.envs.models.flycrane import (
    ANGLE_INDICES,
    N_QUADS,
    Q_DIM,
    FlyCraneModel,
)
from multilift.envs.models.reference import Reference
from multilift.envs.models.rotations import quats_to_rots, wrap_angle

_GAINS_FILE = "controllers/flycrane_robust.yaml"
#: Measurement keys the controller reads and their per-copy shapes.
MEASURED = {"quad_pos": (N_QUADS, 3), "load_pos": (3,), "load_quat": (4,)}
REQUIRED_KEYS = tuple(MEASURED)


class FlyCraneRobustGains(StrictModel):
    """Gain of eq. (5).

    Attributes:
        k_q: Configuration gain, K_q = k_q I_9 (1/s).
    """

    k_q: PositiveFloat


def default_gains() -> dict[str, Any]:
    """The shipped gains, read from ``configs/controllers/flycrane_robust.yaml``."""
    ref = resources.files("multilift.configs").joinpath(_GAINS_FILE)
    return yaml.safe_load(ref.read_text(encoding="utf-8"))


def configuration_error(q_desired: ArrayLike, q: ArrayLike) -> NDArray[np.float64]:
    """e_q = q_d - q (9,), with the Euler and cable-pair angle errors wrapped to (-pi, pi].

    Batched: q_d and q (..., 9) (broadcast) give (..., 9).

    Raises:
        ValueError: unless both are 9-vectors (or batches of them).
    """
    q_desired, q = np.asarray(q_desired, dtype=float), np.asarray(q, dtype=float)
    if q_desired.shape[-1:] != (Q_DIM,) or q.shape[-1:] != (Q_DIM,):
        raise ValueError(f"q_d and q must be (9,), got {q_desired.shape} and {q.shape}")
    err = q_desired - q
    err[..., ANGLE_INDICES] = wrap_angle(err[..., ANGLE_INDICES])
    return err


class FlyCraneRobustController(Controller):
    """Robust kinematic outer loop (5); outputs reference velocities v_R* (3, 3), m/s.

    ``compute`` also takes N copies at once (arrays with a leading batch axis) and
    returns (N, 3, 3); see :meth:`compute`.

    Args:
        model: The nominal model the controller believes (J_hat and the inverse map).
        gains: The configuration gain k_q.
    """

    action_level = "velocity"

    def __init__(self, model: FlyCraneModel, gains: FlyCraneRobustGains) -> None:
        self.model = model
        self.gains = gains

    @classmethod
    def from_config(
        cls, model: FlyCraneModel, gains: Mapping[str, Any] | None = None
    ) -> FlyCraneRobustController:
        """Build with the shipped gain, with ``gains`` merged over it.

        Args:
            model: The nominal model.
            gains: Overrides, e.g. ``{"k_q": 0.5}``.

        Raises:
            ValueError: naming each unknown or invalid field.
        """
        try:
            parsed = FlyCraneRobustGains.model_validate({**default_gains(), **(gains or {})})
        except ValidationError as err:
            raise validation_error_to_value_error(err, "flycrane_robust gains") from None
        return cls(model, parsed)

    @staticmethod
    def _check_keys(measurement: Measurement) -> None:
        missing = [k for k in REQUIRED_KEYS if k not in measurement]
        if missing:
            raise ValueError(f"measurement lacks {missing} (needs {list(REQUIRED_KEYS)})")

    def _configuration(self, measured: Mapping[str, NDArray[np.float64]]) -> NDArray[np.float64]:
        """The configurations q (N, 9) of the measured arrays (N, ...) of :data:`MEASURED`."""
        quat = measured["load_quat"]
        norm = np.linalg.norm(quat, axis=-1)
        bad = ~(np.isfinite(norm) & (norm >= 1e-12))
        if np.any(bad):
            e = int(np.flatnonzero(bad)[0])
            where = f"copy {e}: " if quat.shape[0] > 1 else ""
            raise ValueError(
                f"{where}load_quat must be 4 finite numbers (w, x, y, z), got {quat[e]!r}"
            )
        rot = quats_to_rots(quat / norm[:, None])
        return self.model.configuration_from_poses(measured["quad_pos"], measured["load_pos"],
                                                   rot)

    def configuration(self, measurement: Measurement) -> NDArray[np.float64]:
        """Measured configuration q (9,) through the nominal inverse kinematics.

        Batched: arrays with a leading axis N give q (N, 9).

        Raises:
            ValueError: if a required key is missing, a shape is wrong (naming the
                field), or the poses are infeasible.
        """
        self._check_keys(measurement)
        batched, measured = batch_measurement(measurement, MEASURED)
        q = self._configuration(measured)
        return q if batched else q[0]

    def compute(self, measurement: Measurement, reference: Reference) -> NDArray[np.float64]:
        """Reference velocities v_R* (3, 3), m/s, world frame; row k is quadrotor k.

        Batched over N copies: ``quad_pos`` (N, 3, 3) m, ``load_pos`` (N, 3) m,
        ``load_quat`` (N, 4) and the reference's pos (N, 9) (m, rad) and vel (N, 9)
        (m/s, rad/s) give (N, 3, 3); one copy is the batch N = 1.

        Raises:
            ValueError: on a missing key, a wrong shape (naming the field), or
                infeasible poses (naming the copy when batched).
        """
        self._check_keys(measurement)
        inputs = batch_inputs(measurement, MEASURED, reference, Q_DIM,
                              reference_groups=(("vel",), ("pos",)))
        q = self._configuration(inputs.measurement)
        e_q = configuration_error(inputs.pos, q)
        w = self.gains.k_q * e_q + inputs.vel
        v_ref = (self.model.jacobian(q) @ w[..., None])[..., 0]  # eq. (5)
        return inputs.unbatch(v_ref.reshape(-1, N_QUADS, 3))
