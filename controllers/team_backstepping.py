"""The ACTS backstepping for a team of n quadrotors on a point mass (minimum-norm tensions).

ACTS paper, "Backstepping Controller": the outer loop chooses the thrust vectors

    f^d = D (Xdd_d + k_D e_dot + k_P e) + G_total,    e = X_d - X,

on the inverse dynamic model of "Dynamic Modelling", here for any team:
X = [x_p, phi_1, theta_1, ..., phi_n, theta_n] and the paper's cable link
t = -W^{-1}(m_p g + w_e) generalised to the minimum-norm tensions
t = W^+ (m_p xddot_p - m_p g - w_e) of the redundant team
(:meth:`~multilift.envs.models.cable_team.PointLoadTeamModel.dynamics_terms`). For n = 3,
W^+ = W^{-1} and the thrusts are the ACTS backstepping's (to rounding: tested). The onboard
attitude loop of each quadrotor turns f_i^d into an orientation and a collective thrust.
A team of two is flown by :class:`~multilift.controllers.pair_backstepping.PairBackstepping`
(its two cables span a plane only; the load is moved across it by the plane's tilt).

The gains are the ACTS backstepping's, from ``configs/controllers/acts_backstepping.yaml``
(one value per block there; here a block may also list 3 position or 2n angle gains).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from multilift.configs.files import deep_merge
from multilift.controllers.acts_backstepping import GAIN_BLOCKS, default_gains
from multilift.controllers.base import Controller, Measurement, batch_inputs
from multilift.envs.models.cable_team import PointLoadTeamModel
from multilift.envs.models.reference import Reference
from multilift.envs.models.rotations import wrap_angles

FloatArray = NDArray[np.float64]


def team_gains(value: Any, n: int, name: str) -> FloatArray:
    """A gain vector (3 + 2n,) from a scalar, 3 + 2n values, or per-block values.

    Blocks ``position`` (a scalar or 3 values) and ``angles`` (a scalar or 2n values).

    Raises:
        ValueError: naming ``name`` (and the block) when a size or a sign is wrong.
    """
    sizes = {"position": 3, "angles": 2 * n}
    if isinstance(value, Mapping):
        if set(value) != set(GAIN_BLOCKS):
            raise ValueError(f"{name}: gain blocks must be exactly {sorted(GAIN_BLOCKS)}, "
                             f"got {sorted(value)}")
        parts = [_block(value[b], sizes[b], f"{name}.{b}") for b in ("position", "angles")]
        gains = np.concatenate(parts)
    else:
        gains = _block(value, 3 + 2 * n, name)
    if not np.all(np.isfinite(gains)) or np.any(gains <= 0):
        raise ValueError(f"{name}: gains must be finite and positive, got {gains.tolist()}")
    return gains


def merged_gains(defaults: dict[str, Any], gains: Mapping[str, Any] | None,
                 allowed: set[str], label: str) -> dict[str, Any]:
    """``gains`` merged over ``defaults``; a key outside ``allowed`` is refused, named.

    Raises:
        ValueError: naming the unknown keys and the allowed ones.
    """
    merged = deep_merge(defaults, gains or {})
    unknown = set(merged) - allowed
    if unknown:
        raise ValueError(f"{label} gains: unknown keys {sorted(unknown)}; allowed "
                         f"{sorted(allowed)}")
    return merged


def _block(value: Any, size: int, name: str) -> FloatArray:
    if isinstance(value, bool) or not isinstance(value, (int, float, Sequence)):
        raise ValueError(f"{name}: a number or {size} numbers, got {value!r}")
    arr = np.broadcast_to(np.asarray(value, dtype=float), (size,)) if np.ndim(value) == 0 else (
        np.asarray(value, dtype=float))
    if arr.shape != (size,):
        raise ValueError(f"{name}: needs 1 or {size} gains, got {arr.size}")
    return arr.copy()


class TeamBackstepping(Controller):
    """Backstepping on a point-load team's inverse dynamic model; thrust vectors (n, 3), N.

    Batched as :class:`~multilift.controllers.acts_backstepping.ACTSBackstepping`: arrays
    with a leading axis N give (N, n, 3).

    Args:
        model: The nominal team model the controller believes.
        k_p: Proportional gains k_P (3 + 2n,), 1/s^2.
        k_d: Derivative gains k_D (3 + 2n,), 1/s.
    """

    action_level = "thrust_vector"

    def __init__(self, model: PointLoadTeamModel, k_p: FloatArray, k_d: FloatArray) -> None:
        self.model = model
        self._k_p = team_gains(list(k_p), model.n, "k_p")
        self._k_d = team_gains(list(k_d), model.n, "k_d")
        n = model.n
        self._azimuths = np.array([False] * 3 + [True, False] * n)  # phi_i wrap, theta_i not
        self._tails = {"quad_pos": (n, 3), "quad_vel": (n, 3), "load_pos": (3,),
                       "load_vel": (3,)}

    @property
    def k_p(self) -> FloatArray:
        """Proportional gains k_P (3 + 2n,), 1/s^2 (a copy)."""
        return self._k_p.copy()

    @property
    def k_d(self) -> FloatArray:
        """Derivative gains k_D (3 + 2n,), 1/s (a copy)."""
        return self._k_d.copy()

    @classmethod
    def from_config(cls, model: PointLoadTeamModel,
                    gains: Mapping[str, Any] | None = None) -> TeamBackstepping:
        """Build with the shipped ACTS gains, ``gains`` merged over them.

        Raises:
            ValueError: naming an unknown key or an invalid gain.
        """
        merged = merged_gains(default_gains(), gains, {"k_p", "k_d"}, "backstepping")
        return cls(model, team_gains(merged["k_p"], model.n, "k_p"),
                   team_gains(merged["k_d"], model.n, "k_d"))

    def compute(self, measurement: Measurement, reference: Reference) -> FloatArray:
        """Thrust vectors f_i^d (n, 3), N, world frame, from the measured state.

        Args:
            measurement: ``quad_pos`` (n, 3) m, ``quad_vel`` (n, 3) m/s, ``load_pos`` (3,)
                m, ``load_vel`` (3,) m/s (each with a leading N if batched).
            reference: Desired X (3 + 2n,) or (N, 3 + 2n), with its rates and accelerations.

        Raises:
            ValueError: on a missing measurement, wrong shapes, or a singular configuration.
        """
        missing = set(self._tails) - set(measurement)
        if missing:
            raise ValueError(f"measurement lacks {sorted(missing)}")
        inputs = batch_inputs(measurement, self._tails, reference, self.model.size,
                              reference_groups=(("vel", "acc"), ("pos",)))
        assert inputs.acc is not None  # requested in reference_groups
        m = inputs.measurement
        X, X_dot = self.model.state_from_positions(m["quad_pos"], m["quad_vel"],
                                                   m["load_pos"], m["load_vel"])
        X_ddot = self._commanded_acceleration(X, X_dot, inputs.pos, inputs.vel, inputs.acc)
        return inputs.unbatch(self.model.inverse_dynamics(X, X_dot, X_ddot))

    def _commanded_acceleration(self, X: FloatArray, X_dot: FloatArray, pos: FloatArray,
                                vel: FloatArray, acc: FloatArray) -> FloatArray:
        """The outer loop's Xddot (N, 3 + 2n) of the state and the reference (N, 3 + 2n)."""
        e = wrap_angles(pos - X, self._azimuths)
        # ACTS paper, Backstepping Controller: f^d = D (Xdd_d + k_D e_dot + k_P e) + G.
        return acc + self._k_d * (vel - X_dot) + self._k_p * e
