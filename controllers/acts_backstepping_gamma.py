"""backstepping-gamma: ACTS backstepping behind a reference shaper that keeps gamma large.

A fixed shape loses the load when the required wrench leaves its available wrench set
(ACTS paper, "Dynamic Trajectory - Results"; eq. (3) and "Effect of Dynamics on Wrench
Space"). The ACTS can change shape: its cable angles C are controlled coordinates. This
controller keeps the load reference x_d and replaces the reference's cable angles, at
every control step, by a shape chosen to keep the dynamic capacity margin

    gamma(C; w),    w = m_p (xdd_d - g)    (the required wrench, quadrotors alike),

as large as the bounds allow, and flies that reference with
:class:`~multilift.controllers.acts_backstepping.ACTSBackstepping` (same gains).

The optimisation: a small search over a parametrised family, the tilted symmetric cone
of :mod:`multilift.envs.models.wrench.shapes` (half-angle theta_c, tilt tau of the cone
axis). gamma is a Euclidean distance, unchanged when cables, required wrench and
apparent weights ``m_i (g - xdd_p)`` rotate together, so the best shape for an
accelerating load is the best static cone turned towards ``xdd_p - g``: the family holds
that optimum, in two parameters, where a search over all six angles would need a
gradient through gamma's kinks (it is piecewise smooth: the limiting facet changes).
Each step evaluates gamma with the library's compiled margin (the env's ``info
["capacity_margin"]`` code) on a 5 x 5 grid within 3 deg of the last best
(theta_c, alpha), refined twice: 75 shapes, warm-started (the first step searches the
whole family). The psi of the tilt follows the horizontal reference acceleration.

How far it departs from the reference's shape: the reference's own cone
``p_ref = (mean theta_i, 0)`` is kept while its gamma is above ``gamma_reserve``; below,
the goal is ``delta* = s (p* - p_ref)`` with ``s = 1 - gamma_ref / gamma_reserve``
(clipped to [0, 1]: all the way to the best cone p* at gamma_ref = 0). Moving the
quadrotors costs thrust the margin does not count (it assumes them accelerating with
the load), so a margin beyond the reserve is not worth a shape change, and in
``acts/hover`` and ``acts/trig-*`` the reference's shape is flown unchanged.

Bounds (``configs/controllers/acts_backstepping_gamma.yaml``): every cable's angle from
the vertical in [theta_min, theta_max], the quadrotors at least ``min_distance`` apart,
the tilt at most ``max_tilt`` (checked on every shape the search and the shaper use);
every cable direction turning at most ``max_rate`` rad/s with an angular acceleration
of at most ``max_acceleration``. The offset delta follows delta* through a critically
damped second-order filter, ``dd = w^2 (delta* - delta) - 2 w d``, its acceleration and
rate scaled down to their bounds and its tilt shortened to stay in bounds; where the
step would leave less margin than the reference's own shape, the shape steps back
towards it (the one move exempt from the rate bound) until it does not. The shaped
angles ``C_ref + C(p_ref + delta) - C(p_ref)`` and their rates and accelerations
(central differences over t +- h, h = 1 ms) go to backstepping, so its feedforward
sees the shape's motion; while delta = 0 they are the reference's, bit for bit.
"""

from __future__ import annotations

from collections.abc import Mapping
from importlib import resources
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray
from pydantic import PositiveFloat, ValidationError

from multilift.configs.files import validation_error_to_value_error
from multilift.configs.schema import StrictModel
from multilift.controllers.acts_backstepping import ACTSBackstepping
from multilift.controllers.base import Controller, Measurement
from multilift.envs.models.acts_geometry import cable_angles, unit_vectors
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.reference import Reference
from multilift.envs.models.rotations import wrap_angle
from multilift.envs.models.wrench.shapes import ShapeBounds, ShapeFamily, best_shape

_SETTINGS_FILE = "controllers/acts_backstepping_gamma.yaml"
#: Time step (s) of the central differences giving the shaped angles' rates.
_H = 1e-3


class ShaperSettings(StrictModel):
    """Bounds and dynamics of the reference shaper.

    Attributes:
        theta_min_deg: Smallest cable angle from the vertical, deg.
        theta_max_deg: Largest cable angle from the vertical, deg.
        min_distance_m: Smallest distance between two quadrotors, m.
        max_tilt_deg: Largest tilt of the cone axis from the vertical, deg.
        max_rate_rad_s: Largest turn rate of a cable's direction, rad/s.
        max_acceleration_rad_s2: Largest angular acceleration of a cable's direction
            the shaper asks, rad/s^2 (times l: the quadrotor's, m/s^2).
        gamma_reserve_n: gamma (N) of the reference's own shape above which the
            shaper keeps it; below, it moves towards the best shape, all the way at 0.
        bandwidth_rad_s: Natural frequency of the shaping filter, rad/s.
        n_grid: Grid points per parameter of the search at each step (>= 3).
        window_deg: Half-width of each step's search around the last best shape, deg.
    """

    theta_min_deg: PositiveFloat
    theta_max_deg: PositiveFloat
    min_distance_m: float
    max_tilt_deg: float
    max_rate_rad_s: PositiveFloat
    max_acceleration_rad_s2: PositiveFloat
    gamma_reserve_n: PositiveFloat
    bandwidth_rad_s: PositiveFloat
    n_grid: int
    window_deg: PositiveFloat

    def bounds(self) -> ShapeBounds:
        """The shape bounds (rad, m); raises ``ValueError`` naming a bad one."""
        if self.n_grid < 3:
            raise ValueError(f"shaper n_grid must be >= 3, got {self.n_grid}")
        return ShapeBounds(np.radians(self.theta_min_deg), np.radians(self.theta_max_deg),
                           self.min_distance_m, np.radians(self.max_tilt_deg))


def default_settings() -> dict[str, Any]:
    """The shipped shaper settings (``configs/controllers/acts_backstepping_gamma.yaml``)."""
    ref = resources.files("multilift.configs").joinpath(_SETTINGS_FILE)
    return yaml.safe_load(ref.read_text(encoding="utf-8"))


class ACTSBacksteppingGamma(Controller):
    """Backstepping on a gamma-shaped reference; thrust vectors (3, 3), N. One copy only.

    Args:
        backstepping: The backstepping that flies the shaped reference.
        cable_model: The nominal cable model (for gamma), the same config as the
            backstepping's.
        settings: The shaper's bounds and dynamics.
    """

    action_level = "thrust_vector"

    def __init__(self, backstepping: ACTSBackstepping, cable_model: CableSystemModel,
                 settings: ShaperSettings) -> None:
        self.backstepping = backstepping
        self.cable_model = cable_model
        self.settings = settings
        self._bounds = settings.bounds()
        self._family: ShapeFamily | None = None
        self.reset()

    @classmethod
    def from_config(cls, cfg: Any, gains: Mapping[str, Any] | None = None
                    ) -> ACTSBacksteppingGamma:
        """Build from the nominal system config.

        Args:
            cfg: The nominal :class:`~multilift.configs.schema.SystemConfig` (ACTS).
            gains: Backstepping gain overrides, and ``shaper``: overrides of the shaper
                settings, e.g. ``{"shaper": {"max_rate_rad_s": 2.0}, "k_p": 20.0}``.

        Raises:
            ValueError: naming each unknown or invalid field.
        """
        from multilift.envs.models.acts import ACTSModel

        overrides = dict(gains or {})
        shaper = overrides.pop("shaper", None) or {}
        try:
            settings = ShaperSettings.model_validate({**default_settings(), **shaper})
        except ValidationError as err:
            raise validation_error_to_value_error(err, "backstepping-gamma shaper") from None
        cable_model = CableSystemModel.from_config(cfg)
        base = ACTSBackstepping.from_config(ACTSModel.from_cable_model(cable_model), overrides)
        return cls(base, cable_model, settings)

    def reset(self) -> None:
        """Forget the shape: the next call starts from the reference's own."""
        self._delta = np.zeros(3)  # shaped cone minus the reference's, (theta_c, tau), rad
        self._delta_dot = np.zeros(3)
        self._delta_ddot = np.zeros(3)
        self._best = np.zeros(3)  # the best cone p*, warm start of the search
        self._goal = np.zeros(3)  # the filter's goal delta*
        self._time: float | None = None
        #: The last shaped reference; gamma (N) of its shape, the reference's, the best.
        self.shaped: Reference | None = None
        self.shape_margin = np.nan
        self.reference_margin = np.nan
        self.target_margin = np.nan

    def _family_of(self, reference: Reference) -> ShapeFamily:
        """The family around the reference's azimuths (rebuilt when they change)."""
        az = np.asarray(reference.pos[3::2], dtype=float)
        fam = self._family
        if fam is None or not np.allclose(fam.azimuths, az):
            self._family = fam = ShapeFamily.from_model(self.cable_model, az, self._bounds)
        return fam

    def _angles(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """Cable angles C (6,), rad, of the cone p = (theta_c, tau)."""
        assert self._family is not None
        u = self._family.directions(p[0], p[1:])
        return cable_angles(u * self._family.lengths[:, None], np.zeros(3))

    def _search(self, acc: NDArray[np.float64], first: bool) -> NDArray[np.float64]:
        """The best cone p* (3,) at load acceleration ``acc``, warm-started unless first."""
        assert self._family is not None
        s = self.settings
        near = None if first else (self._best[0], float(np.hypot(*self._best[1:])))
        theta_c, tau, gamma = best_shape(
            self._family, acc, n_grid=9 if first else s.n_grid, refinements=2,
            near=near, window=np.radians(s.window_deg))
        self.target_margin = gamma
        return np.array([theta_c, *tau])

    def _cable_rate(self, p: NDArray[np.float64], direction: NDArray[np.float64]) -> float:
        """Largest |du_i/ds| of the cones p + s direction at s = 0 (central difference)."""
        assert self._family is not None
        u = self._family.directions(np.array([p[0] + _H * direction[0], p[0] - _H * direction[0]]),
                                    np.stack([p[1:] + _H * direction[1:],
                                              p[1:] - _H * direction[1:]]))
        return float(np.max(np.linalg.norm(u[0] - u[1], axis=-1))) / (2 * _H)

    def _feasible(self, p: NDArray[np.float64]) -> bool:
        """Whether the cone p = (theta_c, tau) keeps the bounds."""
        assert self._family is not None
        return bool(self._family.feasible(p[0], p[1:]))

    def _in_bounds(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """P with theta_c in the cone range and the tilt shortened until it keeps the bounds."""
        assert self._family is not None
        lo, hi = self._family.cone_range
        q = np.array([np.clip(p[0], lo, hi), *p[1:]])
        if self._family.feasible(q[0], q[1:]):
            return q
        low, high = 0.0, 1.0  # bisection on the tilt's scale: 0 is in bounds
        for _ in range(10):  # to 0.1 % of the tilt
            mid = 0.5 * (low + high)
            low, high = (mid, high) if self._family.feasible(q[0], mid * q[1:]) else (low, mid)
        return np.array([q[0], *(low * q[1:])])

    def _no_worse(self, delta: NDArray[np.float64], cone: NDArray[np.float64],
                  reference: Reference) -> NDArray[np.float64]:
        """The offset shortened (by bisection) until its cone's gamma is >= the reference's.

        delta = 0 (the reference's shape) always qualifies, and the shortened cone stays
        in bounds (the untilted cone and every shorter tilt of one in bounds do). This
        step back towards the reference's shape is the one move exempt from the rate
        bound: the margin is never below the fixed shape's.
        """
        fam = self._family
        assert fam is not None
        acc = np.asarray(reference.acc[:3], dtype=float)

        def enough(scale: float) -> bool:
            q = cone + scale * delta
            return fam.margin(q[0], q[1:], acc) >= self.reference_margin

        if enough(1.0):
            return delta
        low, high = 0.0, 1.0
        for _ in range(10):  # to 0.1 % of the offset
            mid = 0.5 * (low + high)
            low, high = (mid, high) if enough(mid) else (low, mid)
        return low * delta

    def _goal_of(self, reference: Reference, cone: NDArray[np.float64], first: bool
                 ) -> NDArray[np.float64]:
        """The filter's goal delta*: towards the best cone as the reference's gamma falls.

        ``delta* = s (p* - p_ref)``, ``s = clip(1 - gamma_ref / gamma_reserve, 0, 1)``.
        """
        assert self._family is not None
        acc = np.asarray(reference.acc[:3], dtype=float)
        u_ref = unit_vectors(reference.pos[3:])
        self.reference_margin = float(self._family.margins(u_ref[None], acc)[0])
        self._best = self._search(acc, first)
        share = float(np.clip(1.0 - self.reference_margin / self.settings.gamma_reserve_n,
                              0.0, 1.0))
        return self._in_bounds(cone + share * (self._best - cone)) - cone

    def _step(self, reference: Reference, cone: NDArray[np.float64]) -> None:
        """Advance the shaped offset delta (and its rates) to the reference's time."""
        t = float(reference.time)
        first = self._time is None
        dt = 0.0 if first else t - float(self._time)  # type: ignore[arg-type]
        self._time = t
        goal = self._goal_of(reference, cone, first)
        if dt <= 0.0:
            self._goal = goal
            return
        self._goal = goal
        s = self.settings
        w = s.bandwidth_rad_s
        d_ddot = w * w * (goal - self._delta) - 2.0 * w * self._delta_dot
        accel = self._cable_rate(cone + self._delta, d_ddot)
        if accel > s.max_acceleration_rad_s2:
            d_ddot *= s.max_acceleration_rad_s2 / accel
        d_dot = self._delta_dot + d_ddot * dt
        rate = self._cable_rate(cone + self._delta, d_dot)
        if rate > s.max_rate_rad_s:
            d_dot *= s.max_rate_rad_s / rate
        now, step = cone + self._delta, cone + self._delta + d_dot * dt
        # Out of bounds (the reference's shape outside them), the filter brings it in.
        if self._feasible(now):
            step = self._in_bounds(step)
        delta = self._no_worse(step - cone, cone, reference) if self._feasible(cone) else \
            step - cone
        d_dot = (delta - self._delta) / dt
        self._delta_ddot = (d_dot - self._delta_dot) / dt
        self._delta, self._delta_dot = delta, d_dot

    def shape_reference(self, reference: Reference) -> Reference:
        """The reference with the shaper's change of its cable angles (one copy).

        The reference's shape is read as a cone ``p_ref = (mean theta_i, 0)``; the
        shaped angles are ``C_ref + C(p_ref + delta) - C(p_ref)``, exactly the
        reference's while delta is 0.

        Raises:
            ValueError: for a batched reference (the shaper keeps one copy's state).
        """
        if np.ndim(reference.pos) != 1:
            raise ValueError("backstepping-gamma flies one copy: its shaper keeps state; "
                             f"got a reference batch of shape {np.shape(reference.pos)}")
        fam = self._family_of(reference)
        cone = np.array([np.mean(reference.pos[4::2]), 0.0, 0.0])
        self._step(reference, cone)
        cone_dot = np.array([np.mean(reference.vel[4::2]), 0.0, 0.0])
        cone_ddot = np.array([np.mean(reference.acc[4::2]), 0.0, 0.0])
        offsets = []
        for sign in (0.0, 1.0, -1.0):  # delta C at t, t + h, t - h
            dt, half = sign * _H, 0.5 * _H**2 * abs(sign)
            ref_cone = cone + dt * cone_dot + half * cone_ddot
            shaped = ref_cone + self._delta + dt * self._delta_dot + half * self._delta_ddot
            offsets.append(wrap_angle(self._angles(shaped) - self._angles(ref_cone)))
        now, ahead, behind = offsets
        c = reference.pos[3:] + now
        c_dot = reference.vel[3:] + (ahead - behind) / (2 * _H)
        c_ddot = reference.acc[3:] + (ahead - 2 * now + behind) / _H**2
        self.shape_margin = float(fam.margins(unit_vectors(c)[None], reference.acc[:3])[0])
        self.shaped = Reference(
            time=reference.time,
            pos=np.concatenate([reference.pos[:3], c]),
            vel=np.concatenate([reference.vel[:3], c_dot]),
            acc=np.concatenate([reference.acc[:3], c_ddot]),
        )
        return self.shaped

    def compute(self, measurement: Measurement, reference: Reference) -> NDArray[np.float64]:
        """Thrust vectors f_i^d (3, 3), N, world frame: backstepping on the shaped reference.

        Args:
            measurement: As :meth:`ACTSBackstepping.compute` (one copy).
            reference: Desired X (9,) with rates and accelerations; its cable angles
                set only the starting shape (azimuths, mean theta).

        Raises:
            ValueError: for a batched reference, or as :meth:`ACTSBackstepping.compute`.
        """
        return self.backstepping.compute(measurement, self.shape_reference(reference))
