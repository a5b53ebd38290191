"""The team backstepping told which quadrotor failed: the load re-allocated to the others.

Before any fault it is :class:`~multilift.controllers.team_backstepping.TeamBackstepping`.
The runner reports a failed quadrotor f through :meth:`InformedTeamBackstepping.notify_fault`
(the bench calls it at the first control period at which that quadrotor's onboard failure
flag, its thrust scale of zero, is up: :attr:`multilift.envs.core.faults.FaultSchedule.lost`).
From then on the controller flies the live team alone, as the ACTS paper's backstepping
("Backstepping Controller", f^d = D (Xdd_d + k_D e_dot + k_P e) + G) on the inverse
dynamic model of the n - 1 live quadrotors and cables, with the minimum-norm tensions
t = W_live^+ (m_p xddot_p - m_p g - w_e) over the live cables
(:meth:`~multilift.envs.models.cable_team.PointLoadTeamModel.dynamics_terms`), where the
failed quadrotor's cable is a known external force on the load, w_e = t_f u_f: the
failed quadrotor (mass m_f) swings on its taut cable of length l_f below the load, so
along the cable m_f (g - xddot_f) . u_f = t_f with u_f . xddot_f = u_f . xddot_p -
l_f |u_f_dot|^2, i.e. t_f = m_f (u_f . (g - xddot_p) + l_f |u_f_dot|^2), measured
positions and velocities and the commanded load acceleration; zero when the cable is slack.
Two guards keep the live team's command physical: a live cable whose minimum-norm tension
falls below :data:`MIN_TENSION_N` (a push) is given that tension instead, and each thrust
vector is kept within the thrust limit lift first (:func:`lift_first`), not clipped per
axis.

The live cables' reference moves in ``reshape_time_s`` (a rest-to-rest quintic) from
their reference azimuths to azimuths spread evenly
(:func:`~multilift.envs.models.lost_quadrotor.respread_azimuths`): at the home shape a
team of four that loses one leaves the cable opposite the gap without tension (capacity
margin 0), spread evenly it holds the load with a positive margin. The load keeps the
env's reference; the failed quadrotor's command is zero thrust.

One copy at a time after a fault (the fault is one episode's); batched before it, as the
team backstepping.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from multilift.controllers.base import Controller, Measurement
from multilift.controllers.team_backstepping import TeamBackstepping
from multilift.envs.models.cable_team import PointLoadTeamModel
from multilift.envs.models.lost_quadrotor import respread_azimuths
from multilift.envs.models.reference import Reference, quintic_blend

FloatArray = NDArray[np.float64]
#: A cable shorter than this fraction of its length counts as slack (it pulls nothing).
SLACK_LENGTH_FRACTION = 0.98
#: Least tension (N) the live quadrotors keep in their cables after a loss.
MIN_TENSION_N = 0.5
#: Time (s) over which the live cables move to their evenly spread azimuths.
RESHAPE_TIME_S = 2.0


def lift_first(thrust: FloatArray, max_thrust: float) -> FloatArray:
    """Thrust vectors (n, 3) within ``|f| <= max_thrust`` (N), the vertical part first.

    f_z is clipped to [0, f_bar] and the horizontal part shrunk to fit what is left,
    sqrt(f_bar^2 - f_z^2): a saturated quadrotor keeps its lift rather than its direction.
    """
    out = np.array(thrust, dtype=float)
    out[:, 2] = np.clip(out[:, 2], 0.0, max_thrust)
    room = np.sqrt(max_thrust**2 - out[:, 2] ** 2)
    horiz = np.linalg.norm(out[:, :2], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(horiz > room, room / horiz, 1.0)
    out[:, :2] *= scale[:, None]
    return out


class InformedTeamBackstepping(Controller):
    """Team backstepping that re-allocates the load over the live cables after a loss.

    Args:
        model: The nominal team model the controller believes (n >= 4).
        k_p: Proportional gains k_P (3 + 2n,), 1/s^2.
        k_d: Derivative gains k_D (3 + 2n,), 1/s.
        max_thrust: The quadrotors' thrust limit f_bar (N): after a loss the live team's
            commands are kept within it, lift first (:func:`lift_first`).
        reshape_time_s: Time (s) the live cables take to spread evenly after a loss.

    Raises:
        ValueError: for a team of fewer than four, or a reshape time that is not positive.
    """

    action_level = "thrust_vector"

    def __init__(self, model: PointLoadTeamModel, k_p: FloatArray, k_d: FloatArray,
                 max_thrust: float, reshape_time_s: float = RESHAPE_TIME_S) -> None:
        if model.n < 4:
            raise ValueError(f"the informed backstepping needs a team of 4 or more, got "
                             f"{model.n}: the live cables of a smaller one span a plane")
        if not (np.isfinite(reshape_time_s) and reshape_time_s > 0):
            raise ValueError(f"reshape_time_s={reshape_time_s!r} must be a positive number "
                             "of seconds")
        if not (np.isfinite(max_thrust) and max_thrust > 0):
            raise ValueError(f"max_thrust={max_thrust!r} must be a positive force (N)")
        self.model = model
        self.max_thrust = float(max_thrust)
        self.team = TeamBackstepping(model, k_p, k_d)
        self.reshape_time_s = float(reshape_time_s)
        self._k_p, self._k_d = self.team.k_p, self.team.k_d
        #: The lost quadrotor reported by :meth:`notify_fault` (None: the whole team flies).
        self.lost: int | None = None
        self._live: PointLoadTeamModel | None = None
        self._rows = np.arange(model.size)
        #: (start time s, start azimuths, goal azimuths) of the live cables' reshape.
        self._reshape: tuple[float, FloatArray, FloatArray] | None = None

    @classmethod
    def from_config(cls, model: PointLoadTeamModel, max_thrust: float,
                    gains: Mapping[str, Any] | None = None) -> InformedTeamBackstepping:
        """Build with the team backstepping's gains (``gains`` over them) and ``reshape_time_s``.

        Raises:
            ValueError: naming an unknown key or an invalid gain.
        """
        gains = dict(gains or {})
        reshape = gains.pop("reshape_time_s", RESHAPE_TIME_S)
        team = TeamBackstepping.from_config(model, gains)
        return cls(model, team.k_p, team.k_d, max_thrust, reshape)

    def reset(self) -> None:
        """Forget the fault: the next episode starts with the whole team."""
        self.lost = None
        self._live = None
        self._rows = np.arange(self.model.size)
        self._reshape = None

    def notify_fault(self, index: int) -> None:
        """The report that quadrotor ``index``'s motors have failed (it now hangs dead).

        Called by the runner at the first control period the quadrotor's failure flag is
        up; later reports of the same quadrotor are ignored.

        Raises:
            ValueError: for an index outside the team, or a second quadrotor lost.
        """
        if not 0 <= index < self.model.n:
            raise ValueError(f"notify_fault({index}): the team has {self.model.n} "
                             f"quadrotors (0..{self.model.n - 1})")
        if self.lost == index:
            return
        if self.lost is not None:
            raise ValueError(f"notify_fault({index}): quadrotor {self.lost} is already lost; "
                             "the informed backstepping flies a team that lost one")
        keep = np.delete(np.arange(self.model.n), index)
        self.lost = int(index)
        self._live = PointLoadTeamModel(self.model.quad_mass[keep], self.model.lengths[keep],
                                        self.model.load_mass, self.model.gravity)
        self._rows = np.concatenate([np.arange(3), np.ravel([(3 + 2 * i, 4 + 2 * i)
                                                             for i in keep])])

    def compute(self, measurement: Measurement, reference: Reference) -> FloatArray:
        """Thrust vectors f_i^d (n, 3), N, world frame (zero for the lost quadrotor).

        Args:
            measurement: ``quad_pos`` (n, 3) m, ``quad_vel`` (n, 3) m/s, ``load_pos``
                (3,) m, ``load_vel`` (3,) m/s; batched (leading N) only before a fault.
            reference: Desired X (3 + 2n,) of the whole team, with its rates and
                accelerations (the lost cable's part is not used).

        Raises:
            ValueError: on a missing measurement, wrong shapes, a singular configuration,
                or a batch after a fault.
        """
        if self.lost is None:
            return self.team.compute(measurement, reference)
        if np.ndim(measurement["load_pos"]) != 1:
            raise ValueError("after a fault the informed backstepping flies one copy: "
                             "measurement load_pos must be (3,)")
        assert self._live is not None  # set with self.lost
        f, keep = self.lost, np.delete(np.arange(self.model.n), self.lost)
        qp, qv = np.asarray(measurement["quad_pos"]), np.asarray(measurement["quad_vel"])
        lp, lv = np.asarray(measurement["load_pos"]), np.asarray(measurement["load_vel"])
        X, X_dot = self._live.state_from_positions(qp[keep], qv[keep], lp, lv)
        pos, vel, acc = self._live_reference(reference)
        e = pos - X
        e[3::2] = np.angle(np.exp(1j * e[3::2]))  # phi_i wrap, theta_i not
        rows = self._rows
        # ACTS paper, Backstepping Controller, on the live team: Xdd = Xdd_d + k_D e_dot + k_P e,
        # f = D Xdd + G with the minimum-norm tensions of the live cables and w_e.
        X_ddot = acc + self._k_d[rows] * (vel - X_dot) + self._k_p[rows] * e
        w_e = self._dead_cable_force(qp[f], qv[f], lp, lv, X_ddot[:3])
        thrust = np.zeros((self.model.n, 3))
        thrust[keep] = self._live.inverse_dynamics(X, X_dot, X_ddot, external_force=w_e)
        # A cable cannot push: where the minimum-norm tension t_i = (W^+ (m_p (xddot_p - g)
        # - w_e))_i is below MIN_TENSION_N, its quadrotor pulls MIN_TENSION_N instead (f_i
        # carries t_i u_i of its cable, ACTS paper's quadrotor dynamics), keeping it taut.
        u = qp[keep] - lp
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        g = np.array([0.0, 0.0, -self.model.gravity])
        t = np.linalg.pinv(u.T) @ (self.model.load_mass * (X_ddot[:3] - g) - w_e)
        thrust[keep] += np.maximum(MIN_TENSION_N - t, 0.0)[:, None] * u
        return lift_first(thrust, self.max_thrust)

    def _live_reference(self, reference: Reference) -> tuple[FloatArray, FloatArray,
                                                                 FloatArray]:
        """The live coordinates' reference: the env's load, the live cables reshaping."""
        rows, time = self._rows, float(np.asarray(reference.time))
        pos = np.array(reference.pos, dtype=float)[rows]
        vel = np.array(reference.vel, dtype=float)[rows]
        acc = np.array(reference.acc, dtype=float)[rows]
        if self._reshape is None:
            assert self.lost is not None
            start = pos[3::2].copy()
            goal = respread_azimuths(np.asarray(reference.pos, dtype=float)[3::2], self.lost)
            self._reshape = (time, start, goal)
        t0, start, goal = self._reshape
        s = (time - t0) / self.reshape_time_s
        b, b_dot, b_ddot = quintic_blend(s)
        inside = 0.0 < s < 1.0
        pos[3::2] = start + b * (goal - start)
        vel[3::2] = inside * b_dot * (goal - start) / self.reshape_time_s
        acc[3::2] = inside * b_ddot * (goal - start) / self.reshape_time_s**2
        return pos, vel, acc

    def _dead_cable_force(self, quad_pos: FloatArray, quad_vel: FloatArray,
                          load_pos: FloatArray, load_vel: FloatArray,
                          load_acc: FloatArray) -> FloatArray:
        """w_e = t_f u_f (3,), N: the failed quadrotor's pull on the load (module docstring)."""
        assert self.lost is not None
        rel, rel_vel = quad_pos - load_pos, quad_vel - load_vel
        dist, length = float(np.linalg.norm(rel)), float(self.model.lengths[self.lost])
        if dist < SLACK_LENGTH_FRACTION * length:
            return np.zeros(3)
        u = rel / dist
        swing = rel_vel - (rel_vel @ u) * u  # l u_dot
        g = np.array([0.0, 0.0, -self.model.gravity])
        tension = self.model.quad_mass[self.lost] * (u @ (g - load_acc) + swing @ swing / dist)
        return max(tension, 0.0) * u
