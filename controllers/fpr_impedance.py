"""FPR impedance control with the momentum-based external-wrench observer (paper, FPR part).

On the FPR's dynamics M(q) nu_dot + C(q, nu) nu + g(q) = tau + tau_e (eq. 9,
:class:`~multilift.envs.models.fpr.FprModel`), with tau = J^T f:

- the observer (eqs. 10-12) estimates tau_e from the generalized momentum P = M nu:
  tau_e_hat(t) = K_O [P(t) - int (C^T nu - g + tau + tau_e_hat) dt - P(t0)], discretized
  at the control period (the integrand of the previous period, rectangle rule), so that
  on the model the estimate follows a constant tau_e as 1 - exp(-K_O t);
- the impedance law (eqs. 13-17) makes the robot behave as
  M^d (nu_dot^d - nu_dot) + B^d (nu^d - nu) + K^d eps_q = eps_tau with
  eps_tau = -tau_e_hat - tau_e^d (eq. 14):
  tau = M nu_dot^d + M (M^d)^-1 [B^d (nu^d - nu) + K^d eps_q - eps_tau] + C nu + g - tau_e_hat
  (eq. 16) and f = J^-T tau (eq. 17), the thrust vectors sent at the ``thrust_vector``
  level.

eps_q is [p^d - p, the platform's attitude error in its own frame (vee of
(R^T R^d - R^d^T R) / 2), theta^d - theta]. At rest K^d eps_q = -tau_e_hat - tau_e^d: a
constant external wrench displaces the platform by (K^d)^-1 tau_e (the apparent
stiffness is K^d), and in contact at the reference the robot exerts tau_e^d on the
surface. The gains' defaults live only in ``configs/controllers/fpr_impedance.yaml``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from importlib import resources
from typing import Annotated, Any

import numpy as np
import yaml
from numpy.typing import NDArray
from pydantic import AfterValidator, BeforeValidator, ValidationError

from multilift.configs.files import validation_error_to_value_error
from multilift.configs.strict_model import StrictModel
from multilift.controllers.base import Controller, Measurement, batch_inputs
from multilift.envs.models.fpr import FprModel, reduced_state
from multilift.envs.models.reference import Reference
from multilift.envs.models.rotations import quats_to_rots

FloatArray = NDArray[np.float64]
BLOCKS = ("position", "orientation", "legs")
_GAINS_FILE = "controllers/fpr_impedance.yaml"
#: Measurement keys the controller reads and their per-copy shapes.
MEASURED = {"quad_pos": (3, 3), "quad_vel": (3, 3), "load_pos": (3,), "load_vel": (3,),
            "load_quat": (4,), "load_omega": (3,)}


def _expand(value: Any) -> Any:
    """A gain spec (scalar, 9 values, or per-block mapping of scalars or 3 values) as 9."""
    if isinstance(value, (int, float)):
        return (float(value),) * 9
    if isinstance(value, Mapping):
        if set(value) != set(BLOCKS):
            raise ValueError(f"gain blocks must be exactly {list(BLOCKS)}, got {sorted(value)}")
        out: tuple[float, ...] = ()
        for block in BLOCKS:
            v = value[block]
            if isinstance(v, (int, float)):
                v = (float(v),) * 3
            if not isinstance(v, Sequence) or len(v) != 3:
                raise ValueError(f"block {block!r} needs 1 or 3 values, got {v!r}")
            out += tuple(v)
        return out
    return value


def _nine(value: tuple[float, ...]) -> tuple[float, ...]:
    if len(value) != 9:
        raise ValueError(f"needs 9 values (3 position, 3 orientation, 3 legs), got {len(value)}")
    return value


def _positive(value: tuple[float, ...]) -> tuple[float, ...]:
    if any(v <= 0 for v in value):
        raise ValueError(f"must all be > 0, got {value}")
    return value


Gains9 = Annotated[tuple[float, ...], BeforeValidator(_expand), AfterValidator(_nine)]
Positive9 = Annotated[tuple[float, ...], BeforeValidator(_expand), AfterValidator(_nine),
                      AfterValidator(_positive)]


class ImpedanceGains(StrictModel):
    """Diagonal gains of eqs. 12-16 on nu = [v, omega, theta_dot].

    Attributes:
        desired_mass: M^d (kg, kg m^2, kg m^2).
        stiffness: K^d (N/m, N m/rad, N m/rad).
        damping: B^d (N s/m, N m s/rad, N m s/rad).
        observer_gain: K_O (1/s), each below 2 / control period (discrete stability).
        desired_wrench: tau_e^d, the wrench exerted on the environment (N, N m, N m).
    """

    desired_mass: Positive9
    stiffness: Positive9
    damping: Positive9
    observer_gain: Positive9
    desired_wrench: Gains9


def default_gains() -> dict[str, Any]:
    """The shipped gains, read from ``configs/controllers/fpr_impedance.yaml``."""
    ref = resources.files("multilift.configs").joinpath(_GAINS_FILE)
    return yaml.safe_load(ref.read_text(encoding="utf-8"))


def attitude_error(rot: FloatArray, rot_d: FloatArray) -> FloatArray:
    """vee((R^T R_d - R_d^T R) / 2) (3,): the attitude error in the body frame (rad, small)."""
    e = rot.T @ rot_d
    return 0.5 * np.array([e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1]])


class MomentumObserver:
    """Momentum-based external-wrench observer of eqs. 10-12, batched over B rows.

    Args:
        model: The nominal FPR model.
        gain: K_O (9,), 1/s.
    """

    def __init__(self, model: FprModel, gain: FloatArray) -> None:
        self.model = model
        self.gain = np.asarray(gain, dtype=float)
        self.reset()

    def reset(self) -> None:
        """Forget the momentum history (the next update starts from P(t0), estimate 0)."""
        self.estimate: FloatArray | None = None
        self._last: list[tuple[float, FloatArray]] = []
        self._p0: FloatArray | None = None
        self._integral: FloatArray | None = None

    def update(self, time: FloatArray, q: FloatArray, nu: FloatArray, tau_prev: FloatArray,
               terms: list[tuple[FloatArray, FloatArray, FloatArray, FloatArray]] | None = None,
               ) -> FloatArray:
        """The estimate tau_e_hat (B, 9) at ``time`` (B,), s, of q (B, 10) and nu (B, 9).

        ``tau_prev`` (B, 9) is the actuation J^T f held since the previous update;
        ``terms`` the model's (M, C, g, J) of each row where the caller has them.
        """
        rows = q.shape[0]
        if terms is None:
            terms = [self.model.dynamics_terms(q[b], nu[b]) for b in range(rows)]
        momentum = np.stack([terms[b][0] @ nu[b] for b in range(rows)])
        if self.estimate is None or self.estimate.shape[0] != rows:
            self._p0, self._integral = momentum, np.zeros((rows, 9))
            self.estimate = np.zeros((rows, 9))
        else:
            assert self._integral is not None and self._p0 is not None  # set with estimate
            for b in range(rows):  # eq. 12's integrand over the last period
                t0, drift = self._last[b]
                self._integral[b] += (time[b] - t0) * (drift + tau_prev[b] + self.estimate[b])
            self.estimate = self.gain * (momentum - self._integral - self._p0)
        # C^T nu - g of eq. 10 at this sample, for the next period.
        self._last = [(float(time[b]), terms[b][1].T @ nu[b] - terms[b][2])
                      for b in range(rows)]
        return self.estimate


class FprImpedance(Controller):
    """Impedance control (eqs. 13-17) on the observer's estimate (eqs. 10-12).

    Outputs thrust vectors (3, 3), N, world frame; batched over N copies (N, 3, 3).

    Args:
        model: The nominal model the controller believes.
        gains: The impedance and observer gains.
        max_thrust: Each quadrotor's thrust limit (N); f_i is scaled into it, so the
            observer's tau is what the quadrotors are asked for.
    """

    action_level = "thrust_vector"

    def __init__(self, model: FprModel, gains: ImpedanceGains, max_thrust: float) -> None:
        self.model = model
        self.gains = gains
        self.max_thrust = float(max_thrust)
        self._md = np.array(gains.desired_mass)
        self._kd = np.array(gains.stiffness)
        self._bd = np.array(gains.damping)
        self._desired = np.array(gains.desired_wrench)
        self.observer = MomentumObserver(model, np.array(gains.observer_gain))
        self.reset()

    @classmethod
    def from_config(cls, model: FprModel, max_thrust: float,
                    gains: Mapping[str, Any] | None = None) -> FprImpedance:
        """Build with the shipped gains, with ``gains`` merged block by block over them.

        Raises:
            ValueError: naming each unknown or invalid field.
        """
        merged = default_gains()
        for key, value in (gains or {}).items():
            if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
                merged[key] = {**merged[key], **value}
            else:
                merged[key] = value
        try:
            parsed = ImpedanceGains.model_validate(merged)
        except ValidationError as err:
            raise validation_error_to_value_error(err, "impedance gains") from None
        return cls(model, parsed, max_thrust)

    def reset(self) -> None:
        """Reset the observer and the held actuation."""
        self.observer.reset()
        self._tau: FloatArray | None = None
        self._rot: FloatArray | None = None

    @property
    def desired_wrench(self) -> FloatArray:
        """tau_e^d (9,): force on the environment (N, world), torques (N m)."""
        return self._desired.copy()

    def wrench_estimate(self) -> FloatArray | None:
        """The observer's estimate of the wrench on the platform (N, 6), or ``None``.

        Force (N, world) and torque (N m, world); ``None`` before the first call.
        """
        est = self.observer.estimate
        if est is None or self._rot is None:
            return None
        torque = np.einsum("bij,bj->bi", self._rot, est[:, 3:6])
        return np.concatenate([est[:, :3], torque], axis=1)

    def compute(self, measurement: Measurement, reference: Reference) -> FloatArray:
        """Thrust vectors f_i (3, 3), N, world frame (eq. 17), or (N, 3, 3) batched.

        Args:
            measurement: ``quad_pos``, ``quad_vel`` (3, 3), ``load_pos``, ``load_vel``,
                ``load_omega`` (3,), ``load_quat`` (4,) and ``time`` (SI, world frame;
                the platform's angular velocity in its own frame).
            reference: x = [p, eta, theta] (9,) or (N, 9), m and rad, with its rates and
                accelerations.

        Raises:
            ValueError: on missing keys or wrong shapes, naming the field.
        """
        missing = (set(MEASURED) | {"time"}) - set(measurement)
        if missing:
            raise ValueError(f"measurement lacks {sorted(missing)} (the observer integrates "
                             "eq. 12 over the measurement times)")
        inputs = batch_inputs(measurement, MEASURED, reference, 9)
        m, rows = inputs.measurement, inputs.size
        time = np.broadcast_to(np.asarray(measurement["time"], dtype=float), (rows,))
        quat = m["load_quat"] / np.linalg.norm(m["load_quat"], axis=1, keepdims=True)
        rot = quats_to_rots(quat)
        x, x_dot = self.model.coordinates(m["quad_pos"], m["quad_vel"], m["load_pos"],
                                          m["load_vel"], rot, m["load_omega"])
        q = np.concatenate([m["load_pos"], quat, x[:, 6:]], axis=1)
        nu = np.concatenate([m["load_vel"], m["load_omega"], x_dot[:, 6:]], axis=1)
        tau_prev = np.zeros((rows, 9)) if self._tau is None or self._tau.shape[0] != rows \
            else self._tau
        terms = [self.model.dynamics_terms(q[b], nu[b]) for b in range(rows)]
        est = self.observer.update(time, q, nu, tau_prev, terms)
        self._rot = rot
        acc = np.zeros((rows, 9)) if inputs.acc is None else inputs.acc
        thrust = np.empty((rows, 3, 3))
        tau_out = np.empty((rows, 9))
        for b in range(rows):
            qd, nud, nud_dot = reduced_state(inputs.pos[b], inputs.vel[b], acc[b])
            assert nud_dot is not None  # an acceleration is given
            rot_d = quats_to_rots(qd[3:7])
            align = rot[b].T @ rot_d  # desired body rates in the present body frame
            eps_q = np.concatenate([qd[:3] - q[b, :3], attitude_error(rot[b], rot_d),
                                    qd[7:] - q[b, 7:]])
            dnu = np.concatenate([nud[:3] - nu[b, :3], align @ nud[3:6] - nu[b, 3:6],
                                  nud[6:] - nu[b, 6:]])
            nud_dot = np.concatenate([nud_dot[:3], align @ nud_dot[3:6], nud_dot[6:]])
            eps_tau = -est[b] - self._desired  # eq. 14
            mass, coriolis, gravity, jac = terms[b]
            # Eq. 16: tau = M nu_dot^d + M (M^d)^-1 [B^d dnu + K^d eps_q - eps_tau]
            #               + C nu + g - tau_e_hat.
            tau = (mass @ (nud_dot + (self._bd * dnu + self._kd * eps_q - eps_tau) / self._md)
                   + coriolis @ nu[b] + gravity - est[b])
            f = np.linalg.solve(jac.T, tau).reshape(3, 3)  # eq. 17
            norms = np.linalg.norm(f, axis=1, keepdims=True)
            f *= np.minimum(1.0, self.max_thrust / np.maximum(norms, 1e-12))
            thrust[b] = f
            tau_out[b] = jac.T @ f.reshape(9)
        self._tau = tau_out
        return inputs.unbatch(thrust)
