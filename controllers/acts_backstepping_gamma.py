"""backstepping-gamma: ACTS backstepping behind a reference shaper that keeps gamma large.

A fixed shape loses the load when the required wrench leaves its available wrench set
(ACTS paper, "Dynamic Trajectory - Results"; eq. (3) and "Effect of Dynamics on Wrench
Space"). The ACTS can change shape: its cable angles C are controlled coordinates. This
controller keeps the load reference x_d, replaces the reference's cable angles at every
control step by a shaped set, and flies that reference with
:class:`~multilift.controllers.acts_backstepping.ACTSBackstepping` (same gains).

The margin it uses is the dynamic capacity margin with each quadrotor's own
acceleration: the paper's quadrotor dynamics ``f_i v_i + m_i g - t_i u_i = m_i xdd_i``
with DKM2 ``xdd_i = xdd_p + l_i uddot_i``, so quadrotor i's apparent weight is
``m_i (g - xdd_p - l_i uddot_i)`` (:meth:`ShapeFamily.margins` with ``quad_acc``).
Moving a 1 kg quadrotor to change shape costs thrust; a margin that assumes the
quadrotors accelerate with the load does not see it.

The shape: a tilted symmetric cone of :mod:`multilift.envs.models.wrench.shapes`. gamma is
a Euclidean distance, unchanged when cables, required wrench and apparent weights
``m_i (g - xdd_p)`` rotate together, so a cone whose axis follows the apparent gravity
``xdd_p - g`` keeps the margin it has at rest under ``|g - xdd_p|``. The shaper's target
cone is that one, found in closed form at every step (no search):

    tau*(a) = beta(a) a_h / |a_h|,   beta = atan2(|a_h|, g + a_z),
    theta_c* = (theta_min + theta_max) / 2,

with a = xdd_d the reference's load acceleration, a_h its horizontal part, and beta
saturated smoothly (``beta / (1 + (beta / A)^4)^(1/4)``) at the largest tilt A the
bounds allow at theta_c* (``min(max_tilt, (theta_max - theta_min) / 2)``). Following
tau* in phase with a lateral sinusoid also moves the quadrotors less than the load (the
load swings under them), which the dynamic margin counts.

How far it goes: the flown cone is ``p = (b + s (theta_c* - b), s tau*(a))``, a share
s in [0, 1] of the way from the reference's half-angle b (brought into the cone range
the bounds allow) to the target. The share's goal rises to ``1 - gamma_ref /
gamma_reserve`` (clipped to [0, 1]) as the reference shape's own dynamic margin gamma_ref
falls, and falls back at most ``1 / release_s`` per second (a peak hold, so that s does
not swing with each half-cycle of the reference); above the reserve the reference's
shape is flown unchanged, bit for bit (``acts/hover``, ``acts/trig-*``).

The plan is slow enough by the margin: z = (b - theta_ref, s) follows its goal through a
critically damped second-order filter ``zdd = w^2 (z* - z) - 2 w zd``, whose
acceleration is scaled down (bisection) until the flown shape's dynamic margin, with the
quadrotor accelerations that acceleration causes, is at least the smaller of the
reference shape's and that of coasting (zdd = 0), both for the shape's own accelerations
and (given the measurement) for those backstepping will ask; the filter's share of each cable's
turn rate and angular acceleration is also held within ``max_rate`` and
``max_acceleration`` (the tilt's own motion is set by the reference's acceleration).
The cone keeps the cable-angle, distance and tilt bounds by construction (checked by the
tests). Its angles, rates and accelerations (Taylor samples at t +- h, h = 1 ms, central
differences; tau*'s rates from backward differences over the last control steps) go to
backstepping, so its feedforward sees the shape's motion; with s = 0 and b in range the
reference's angles are flown unchanged.

Thrust kept for turning: on the rigid-body scene a quadrotor asked its full thrust has
every rotor at its limit and no differential thrust left to turn; its thrust direction
then lags the command, the load's error and the feedback grow, and the run is lost with
gamma still positive (on the ``ideal_thrust`` fidelity, without attitude dynamics, the
fixed shape holds the dynamic-limit sinusoid at 5 m/s^2 from 45 deg and 7 from 55).
So backstepping's feedback is scaled down (one factor for the team,
:func:`~multilift.controllers.thrust_headroom.limit_feedback`) where it would ask a
quadrotor more than ``max_thrust - thrust_reserve_n``, while leaving it at least
``feedback_headroom_n`` above the reference's own thrust (a heavy load, whose reference
alone needs more than the cap, is still held). Below the cap backstepping's thrusts are
flown bit for bit.
"""

from __future__ import annotations

from collections.abc import Mapping
from importlib import resources
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray
from pydantic import NonNegativeFloat, PositiveFloat, ValidationError

from multilift.configs.files import validation_error_to_value_error
from multilift.configs.strict_model import StrictModel
from multilift.controllers.acts_backstepping import ACTSBackstepping
from multilift.controllers.base import Controller, Measurement
from multilift.controllers.thrust_headroom import limit_feedback
from multilift.envs.models.acts_geometry import cable_angles, unit_vectors
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.reference import Reference
from multilift.envs.models.rotations import wrap_angle
from multilift.envs.models.wrench.shapes import ShapeBounds, ShapeFamily

_SETTINGS_FILE = "controllers/acts_backstepping_gamma.yaml"
#: Time step (s) of the central differences giving the shaped angles' rates.
_H = 1e-3
#: Bisection steps of the margin gate on the filter's acceleration (to 0.4 %).
_GATE_STEPS = 8


class ShaperSettings(StrictModel):
    """Bounds and dynamics of the reference shaper.

    Attributes:
        theta_min_deg: Smallest cable angle from the vertical, deg.
        theta_max_deg: Largest cable angle from the vertical, deg.
        min_distance_m: Smallest distance between two quadrotors, m.
        max_tilt_deg: Largest tilt of the cone axis from the vertical, deg.
        max_rate_rad_s: Largest turn rate of a cable's direction the shaping filter
            adds, rad/s.
        max_acceleration_rad_s2: Largest angular acceleration of a cable's direction
            the shaping filter adds, rad/s^2 (times l: the quadrotor's, m/s^2).
        gamma_reserve_n: gamma (N) of the reference's own shape above which the
            shaper keeps it; below, it moves towards the target cone, all the way at 0.
        release_s: Time (s) in which the share's goal may fall from 1 to 0.
        bandwidth_rad_s: Natural frequency of the shaping filter, rad/s.
        thrust_reserve_n: Thrust (N) below each quadrotor's maximum that backstepping's
            feedback may not take while the reference's own thrust leaves it
            (:func:`~multilift.controllers.thrust_headroom.limit_feedback`): the rotors
            keep differential thrust to turn the quadrotor; 0 lets the feedback take all.
        feedback_headroom_n: Thrust (N) the feedback may always add to the reference's
            own (up to the maximum), whatever the reserve.
    """

    theta_min_deg: PositiveFloat
    theta_max_deg: PositiveFloat
    min_distance_m: float
    max_tilt_deg: float
    max_rate_rad_s: PositiveFloat
    max_acceleration_rad_s2: PositiveFloat
    gamma_reserve_n: PositiveFloat
    release_s: PositiveFloat
    bandwidth_rad_s: PositiveFloat
    thrust_reserve_n: NonNegativeFloat
    feedback_headroom_n: NonNegativeFloat

    def bounds(self) -> ShapeBounds:
        """The shape bounds (rad, m); raises ``ValueError`` naming a bad one."""
        return ShapeBounds(np.radians(self.theta_min_deg), np.radians(self.theta_max_deg),
                           self.min_distance_m, np.radians(self.max_tilt_deg))


def default_settings() -> dict[str, Any]:
    """The shipped shaper settings (``configs/controllers/acts_backstepping_gamma.yaml``)."""
    ref = resources.files("multilift.configs").joinpath(_SETTINGS_FILE)
    return yaml.safe_load(ref.read_text(encoding="utf-8"))


def apparent_gravity_tilt(load_acc: NDArray[np.float64], gravity: float,
                          limit: float) -> NDArray[np.float64]:
    """Tilt tau (2,), rad, of the apparent gravity ``xdd_p - g``, saturated smoothly at limit.

    ``beta = atan2(|a_h|, g + a_z)`` towards the horizontal acceleration a_h, then
    ``beta / (1 + (beta / limit)^4)^(1/4)`` (< limit, rad). Smooth through a_h = 0.
    """
    a_h = np.asarray(load_acc[:2], dtype=float)
    h = float(np.hypot(*a_h))
    vertical = gravity + float(load_acc[2])
    beta = float(np.arctan2(h, vertical))
    # beta / h -> 1 / (g + a_z) as h -> 0: tau is smooth in a_h.
    per = beta / h if h > 1e-9 else 1.0 / vertical
    return a_h * per / (1.0 + (beta / limit) ** 4) ** 0.25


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
        self._theta_target = 0.5 * (self._bounds.theta_min + self._bounds.theta_max)
        self._tilt_limit = min(self._bounds.max_tilt,
                               0.5 * (self._bounds.theta_max - self._bounds.theta_min))
        self._family: ShapeFamily | None = None
        self._thrust_cap = cable_model.max_thrust - settings.thrust_reserve_n
        if not (self._thrust_cap > 0.0).all():
            raise ValueError(f"backstepping-gamma shaper: thrust_reserve_n="
                             f"{settings.thrust_reserve_n} N must be below each quadrotor's "
                             f"max_thrust ({cable_model.max_thrust.min():g} N)")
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
        self._z = np.zeros(2)  # (b - theta_ref, s): half-angle offset (rad), share
        self._z_dot = np.zeros(2)
        self._z_ddot = np.zeros(2)
        self._share_goal = 0.0
        self._tilts: list[tuple[float, NDArray[np.float64]]] = []  # (t, tau*) history
        self._time: float | None = None
        self._period: float | None = None  # the last control period, s
        #: The last shaped reference; the dynamic gamma (N) of its shape and the
        #: reference's, and each quadrotor's acceleration (3, 3), m/s^2, in the shaped one.
        self.shaped: Reference | None = None
        self.shape_margin = np.nan
        self.reference_margin = np.nan
        self.quad_acc = np.full((3, 3), np.nan)

    def _family_of(self, reference: Reference) -> ShapeFamily:
        """The family around the reference's azimuths (rebuilt when they change)."""
        az = np.asarray(reference.pos[3::2], dtype=float)
        fam = self._family
        if fam is None or not np.allclose(fam.azimuths, az):
            self._family = fam = ShapeFamily.from_model(self.cable_model, az, self._bounds)
        return fam

    def _angles(self, cones: NDArray[np.float64]) -> NDArray[np.float64]:
        """Cable angles C (k, 6), rad, of the cones (k, 3) = (theta_c, tau)."""
        assert self._family is not None
        u = self._family.directions(cones[:, 0], cones[:, 1:])
        return cable_angles(u * self._family.lengths[:, None], np.zeros(3))

    def _tilt_rates(self, t: float, tau: NDArray[np.float64]
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Rate and acceleration of tau* (rad/s, rad/s^2): backward differences in time."""
        self._tilts = [*self._tilts[-2:], (t, tau)]
        if len(self._tilts) < 2:
            return np.zeros(2), np.zeros(2)
        (t1, a1), (t2, a2) = self._tilts[-2:]
        rate = (a2 - a1) / (t2 - t1)
        if len(self._tilts) < 3:
            return rate, np.zeros(2)
        t0, a0 = self._tilts[0]
        earlier = (a1 - a0) / (t1 - t0)
        # Second order, uniform steps: (3 tau_k - 4 tau_k-1 + tau_k-2) / 2 dt.
        return rate + 0.5 * (rate - earlier), (rate - earlier) / (0.5 * (t2 - t0))

    def _samples(self, reference: Reference, z: NDArray[np.float64],
                 z_dot: NDArray[np.float64], z_ddot: NDArray[np.float64],
                 tilt: tuple[NDArray[np.float64], ...]) -> NDArray[np.float64]:
        """Shaped cones (3, 3) at t, t + h, t - h (Taylor in z, theta_ref and tau*)."""
        theta = float(np.mean(reference.pos[4::2]))
        theta_dot = float(np.mean(reference.vel[4::2]))
        theta_ddot = float(np.mean(reference.acc[4::2]))
        tau, tau_dot, tau_ddot = tilt
        rows = []
        for dt in (0.0, _H, -_H):
            half = 0.5 * dt * dt
            zs = z + dt * z_dot + half * z_ddot
            base = theta + dt * theta_dot + half * theta_ddot + zs[0]
            share = zs[1]
            tilt_t = tau + dt * tau_dot + half * tau_ddot
            rows.append([base + share * (self._theta_target - base), *(share * tilt_t)])
        return np.array(rows)

    def _reference_samples(self, reference: Reference) -> NDArray[np.float64]:
        """The reference's cable angles (3, 6) at t, t + h, t - h (Taylor)."""
        c, v, a = (np.asarray(x[3:], dtype=float) for x in
                   (reference.pos, reference.vel, reference.acc))
        return np.stack([c, c + _H * v + 0.5 * _H**2 * a, c - _H * v + 0.5 * _H**2 * a])

    def _dynamic_margin(self, angles: NDArray[np.float64], load_acc: NDArray[np.float64]
                        ) -> tuple[float, NDArray[np.float64]]:
        """Dynamic gamma (N) of the angles at t, t + h, t - h (3, 6), and xdd_i (3, 3).

        DKM2: ``xdd_i = xdd_p + l_i uddot_i``, uddot_i by central differences.
        """
        assert self._family is not None
        u = unit_vectors(angles)
        u_ddot = (u[1] - 2.0 * u[0] + u[2]) / _H**2
        quad_acc = load_acc + self._family.lengths[:, None] * u_ddot
        return float(self._family.margins(u[:1], load_acc, quad_acc[None])[0]), quad_acc

    def _commanded_margin(self, measurement: Measurement, reference: Reference,
                          angles: NDArray[np.float64], cache: list[Any]) -> float:
        """Dynamic gamma (N) of what backstepping asks when flying the angles (3, 6).

        The measured shape, the load at the outer loop's commanded acceleration and each
        quadrotor at ``xdd_i = J^-1 Xdd + c`` (DKM2) of the commanded Xdd. ``cache``
        (one list per control step) keeps the last candidate's terms: a candidate with
        the same angles and rates at t differs only in its angle accelerations, which
        enter the commanded Xdd one for one.
        """
        assert self._family is not None
        now, ahead, behind = angles
        vel = (ahead - behind) / (2 * _H)
        acc = (ahead - 2 * now + behind) / _H**2
        if cache and np.array_equal(cache[0], now) and np.array_equal(cache[1], vel):
            _, _, acc0, X_ddot0, J_inv, c, u = cache
            X_ddot = X_ddot0.copy()
            X_ddot[3:] += acc - acc0
        else:
            shaped = Reference(reference.time, np.concatenate([reference.pos[:3], now]),
                               np.concatenate([reference.vel[:3], vel]),
                               np.concatenate([reference.acc[:3], acc]))
            model = self.backstepping.model
            X, X_dot, X_ddot = self.backstepping.commanded(measurement, shaped)
            J_inv, c, u = model.jacobian_inverse(X), model.c(X, X_dot), unit_vectors(X[3:])
            cache[:] = [now, vel, acc, X_ddot, J_inv, c, u]
        quad_acc = (J_inv @ X_ddot + c).reshape(3, 3)
        return float(self._family.margins(u[None], X_ddot[:3], quad_acc[None])[0])

    def _flown_angles(self, reference: Reference, cones: NDArray[np.float64],
                      ref_angles: NDArray[np.float64]) -> NDArray[np.float64]:
        """``C_ref + C(shaped) - C(ref cone)`` at t, t + h, t - h (3, 6), rad.

        ``ref_angles``: C of the reference's cone (:meth:`_angles`), repeated (3, 6).
        """
        return (self._reference_samples(reference)
                + wrap_angle(self._angles(cones) - ref_angles))

    def _filter_turn(self, reference: Reference, z: NDArray[np.float64],
                     direction: NDArray[np.float64], tau: NDArray[np.float64]) -> float:
        """Largest |du_i/ds| of the cones at z + s direction, s = 0, tau* fixed."""
        zero = np.zeros(2)
        tilt = (tau, zero, zero)
        plus = self._samples(reference, z + _H * direction, zero, zero, tilt)[0]
        minus = self._samples(reference, z - _H * direction, zero, zero, tilt)[0]
        assert self._family is not None
        u = self._family.directions(np.array([plus[0], minus[0]]), np.stack([plus[1:],
                                                                             minus[1:]]))
        return float(np.max(np.linalg.norm(u[0] - u[1], axis=-1))) / (2 * _H)

    def _goal(self, reference: Reference, dt: float) -> NDArray[np.float64]:
        """The filter's goal z*: the half-angle brought in range, the share's peak hold."""
        assert self._family is not None
        lo, hi = self._family.cone_range
        theta = float(np.mean(reference.pos[4::2]))
        share = float(np.clip(1.0 - self.reference_margin / self.settings.gamma_reserve_n,
                              0.0, 1.0))
        self._share_goal = max(share, self._share_goal - dt / self.settings.release_s)
        return np.array([np.clip(theta, lo, hi) - theta, self._share_goal])

    def _step(self, reference: Reference, tilt: tuple[NDArray[np.float64], ...],
              measurement: Measurement | None) -> None:
        """Advance z to the reference's time and choose its acceleration (the margin gate)."""
        t = float(reference.time)
        dt = 0.0 if self._time is None else t - float(self._time)
        self._time = t
        acc = np.asarray(reference.acc[:3], dtype=float)
        ref_cone = np.array([[float(np.mean(reference.pos[4::2])), 0.0, 0.0]])
        if dt > 0.0:  # integrate the last step's filter acceleration (semi-implicit)
            self._z_dot = self._z_dot + self._z_ddot * dt
            self._z = self._z + self._z_dot * dt
            self._period = dt
        goal = self._goal(reference, dt)
        s = self.settings
        w = s.bandwidth_rad_s
        z_ddot = w * w * (goal - self._z) - 2.0 * w * self._z_dot
        turn = self._filter_turn(reference, self._z, z_ddot, tilt[0])
        if turn > s.max_acceleration_rad_s2:
            z_ddot *= s.max_acceleration_rad_s2 / turn
        if self._period is not None:  # the next rate within its bound, the share in [0, 1]
            period = self._period
            z_dot = self._z_dot + z_ddot * period
            rate = self._filter_turn(reference, self._z, z_dot, tilt[0])
            if rate > s.max_rate_rad_s:
                z_dot *= s.max_rate_rad_s / rate
            z_ddot = self._share_in_range((z_dot - self._z_dot) / period)
        ref_rows = np.repeat(self._angles(ref_cone), 3, axis=0)

        def margin(scale: float) -> NDArray[np.float64]:
            """The shape's own dynamic margin and (measured) that of what is commanded."""
            cones = self._samples(reference, self._z, self._z_dot, scale * z_ddot, tilt)
            angles = self._flown_angles(reference, cones, ref_rows)
            own = self._dynamic_margin(angles, acc)[0]
            if measurement is None:
                return np.array([own])
            return np.array([own, self._commanded_margin(measurement, reference, angles,
                                                         cache)])

        cache: list[Any] = []
        fixed = np.array([self.reference_margin] if measurement is None else
                         [self.reference_margin,
                          self._commanded_margin(measurement, reference,
                                                 self._reference_samples(reference), [])])
        floor = np.minimum(fixed, margin(0.0))
        scale = 1.0
        if not (margin(1.0) >= floor).all():
            low, high = 0.0, 1.0
            for _ in range(_GATE_STEPS):
                mid = 0.5 * (low + high)
                low, high = (mid, high) if (margin(mid) >= floor).all() else (low, mid)
            scale = low
        self._z_ddot = self._share_in_range(scale * z_ddot)

    def _share_in_range(self, z_ddot: NDArray[np.float64]) -> NDArray[np.float64]:
        """z_ddot with the share's next value (one control period on) kept in [0, 1]."""
        if self._period is None:
            return z_ddot
        period = self._period
        z_dot = self._z_dot + z_ddot * period
        z_dot[1] = np.clip(z_dot[1], -self._z[1] / period, (1.0 - self._z[1]) / period)
        return (z_dot - self._z_dot) / period

    def shape_reference(self, reference: Reference, measurement: Measurement | None = None
                        ) -> Reference:
        """The reference with the shaper's change of its cable angles (one copy).

        Args:
            reference: The reference (one copy).
            measurement: The measured state (as :meth:`compute`): the margin gate then
                counts the accelerations backstepping will ask, feedback included;
                None: the shaped reference's own (feedforward).

        Raises:
            ValueError: for a batched reference (the shaper keeps one copy's state).
        """
        if np.ndim(reference.pos) != 1:
            raise ValueError("backstepping-gamma flies one copy: its shaper keeps state; "
                             f"got a reference batch of shape {np.shape(reference.pos)}")
        self._family_of(reference)
        acc = np.asarray(reference.acc[:3], dtype=float)
        self.reference_margin, self.quad_acc = self._dynamic_margin(
            self._reference_samples(reference), acc)
        tau = apparent_gravity_tilt(acc, self.cable_model.gravity, self._tilt_limit)
        tilt = (tau, *self._tilt_rates(float(reference.time), tau))
        self._step(reference, tilt, measurement)
        if not (self._z.any() or self._z_dot.any() or self._z_ddot.any()):
            self.shape_margin = self.reference_margin
            self.shaped = reference  # the reference's shape, bit for bit
            return reference
        ref_cone = np.array([[float(np.mean(reference.pos[4::2])), 0.0, 0.0]])
        cones = self._samples(reference, self._z, self._z_dot, self._z_ddot, tilt)
        angles = self._flown_angles(reference, cones,
                                    np.repeat(self._angles(ref_cone), 3, axis=0))
        now, ahead, behind = angles
        self.shape_margin, self.quad_acc = self._dynamic_margin(angles, acc)
        self.shaped = Reference(
            time=reference.time,
            pos=np.concatenate([reference.pos[:3], now]),
            vel=np.concatenate([reference.vel[:3], (ahead - behind) / (2 * _H)]),
            acc=np.concatenate([reference.acc[:3], (ahead - 2 * now + behind) / _H**2]),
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
        shaped = self.shape_reference(reference, measurement)
        thrusts = self.backstepping.compute(measurement, shaped)
        if (np.linalg.norm(thrusts, axis=-1) <= self._thrust_cap).all():
            return thrusts
        # The feedback gives way to the attitude loops' reserve (the reference does not).
        X, X_dot, _ = self.backstepping.commanded(measurement, shaped)
        feedforward = self.backstepping.model.inverse_dynamics(X, X_dot, shaped.acc)
        return limit_feedback(feedforward, thrusts, self._thrust_cap,
                              self.cable_model.max_thrust, self.settings.feedback_headroom_n)
