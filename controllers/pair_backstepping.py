"""The team backstepping for a pair of quadrotors: the load across the cables' plane.

Two cables span a plane through the load, so the ACTS paper's load equation (Dynamic
Modelling) m_p xddot_p = m_p g + W t + w_e, W = [u_1 u_2], leaves the load's acceleration
along the plane's normal nu to gravity and the plane's tilt: the team of two has 6 thrust
inputs for 7 coordinates. The minimum-norm tensions W^+ of
:class:`~multilift.controllers.team_backstepping.TeamBackstepping` drop that component of
the commanded acceleration, and the load swings across the plane undamped.

Here the load's position along nu is a flat output of the pair (the paper's "Existing
Controllers: Differential Flatness", X = [x_p, ...]): with the cables' plane tilted by
gamma about its horizontal axis h = z x nu (the tilt that leans its top towards +nu), the
tensions' resultant, which holds the load up, pushes it along nu at

    s'' = g tan(gamma),    s = nu . (x_p - x_p^d),

so s'''' = g sec^2(gamma) gammaddot + 2 g sec^2(gamma) tan(gamma) gammadot^2, and the
tilt's acceleration sets the load's snap. The outer loop places the four poles of that
chain at -lambda (``lateral_pole``):

    s'''' = -(lambda^4 s + 4 lambda^3 s' + 6 lambda^2 s'' + 4 lambda s'''),

solved for gammaddot; s'' and s''' are read from the measured tilt (gamma, gammadot of the
measured plane's normal). The backstepping then flies the other six coordinates as for any
team (ACTS paper, Backstepping Controller, f^d = D (Xdd_d + k_D e_dot + k_P e) + G) with
the reference's cables turned by the measured gamma about h (so their error has no tilt
component), their rates by gammadot and their accelerations by the commanded gammaddot;
the load's commanded acceleration along nu is replaced by the one the measured plane
gives (its tensions in span(W)), so that f = D Xddot + G is the pair's exact inverse
dynamics and W^+ the exact tensions.

The chain assumes the reference's plane vertical (nu horizontal: true of any reference at
rest, the load hanging) and the tensions carrying the load's weight (s'' = g tan(gamma)
while the load does not accelerate vertically); a moving reference's load jerk and snap
along nu are not fed forward (the references of the shipped pair tasks hold the home).
w_e = 0 (the controller, like the team's, is not told of external forces).
"""

from __future__ import annotations

from collections.abc import Mapping
from importlib import resources
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from multilift.configs.files import deep_merge
from multilift.controllers.acts_backstepping import default_gains
from multilift.controllers.team_backstepping import (
    TeamBackstepping,
    merged_gains,
    team_gains,
)
from multilift.envs.models.acts_geometry import cable_frames
from multilift.envs.models.cable_team import PointLoadTeamModel
from multilift.envs.models.rotations import quats_to_rots

FloatArray = NDArray[np.float64]
_GAINS_FILE = "controllers/pair_backstepping.yaml"
_Z = np.array([0.0, 0.0, 1.0])


def pair_default_gains() -> dict[str, Any]:
    """The ACTS backstepping's gains with the shipped ``lateral_pole``.

    From ``configs/controllers/acts_backstepping.yaml`` and
    ``configs/controllers/pair_backstepping.yaml``.
    """
    ref = resources.files("multilift.configs").joinpath(_GAINS_FILE)
    return deep_merge(default_gains(), yaml.safe_load(ref.read_text(encoding="utf-8")))


class PairBackstepping(TeamBackstepping):
    """Backstepping of a team of two on a point load; thrust vectors (2, 3), N.

    Batched as :class:`~multilift.controllers.team_backstepping.TeamBackstepping`.

    Args:
        model: The nominal team model (n = 2) the controller believes.
        k_p: Proportional gains k_P (7,), 1/s^2; the load position's act in the cables'
            plane only (across it the tilt chain's poles rule).
        k_d: Derivative gains k_D (7,), 1/s; likewise.
        lateral_pole: lambda, rad/s: the four poles of the load's motion across the
            cables' plane, at -lambda.

    Raises:
        ValueError: if the team is not of two, or ``lateral_pole`` is not positive.
    """

    def __init__(self, model: PointLoadTeamModel, k_p: FloatArray, k_d: FloatArray,
                 lateral_pole: float) -> None:
        if model.n != 2:
            raise ValueError(f"PairBackstepping flies a team of 2 quadrotors, got {model.n}")
        if (isinstance(lateral_pole, bool) or not isinstance(lateral_pole, (int, float))
                or not (np.isfinite(lateral_pole) and lateral_pole > 0)):
            raise ValueError(f"lateral_pole must be a positive number (rad/s), got "
                             f"{lateral_pole!r}")
        super().__init__(model, k_p, k_d)
        lam = float(lateral_pole)
        # (s + lambda)^4: the coefficients of s, s', s'', s'''.
        self._chain = np.array([lam**4, 4.0 * lam**3, 6.0 * lam**2, 4.0 * lam])

    @classmethod
    def from_config(cls, model: PointLoadTeamModel,
                    gains: Mapping[str, Any] | None = None) -> PairBackstepping:
        """Build with the shipped gains (:func:`pair_default_gains`), ``gains`` over them.

        Raises:
            ValueError: naming an unknown key or an invalid gain.
        """
        merged = merged_gains(pair_default_gains(), gains, {"k_p", "k_d", "lateral_pole"},
                              "pair backstepping")
        return cls(model, team_gains(merged["k_p"], model.n, "k_p"),
                   team_gains(merged["k_d"], model.n, "k_d"), merged["lateral_pole"])

    def _commanded_acceleration(self, X: FloatArray, X_dot: FloatArray, pos: FloatArray,
                                vel: FloatArray, acc: FloatArray) -> FloatArray:
        """Xddot (N, 7): the tilt chain across the plane, the backstepping in it."""
        g = self.model.gravity
        fr_d = cable_frames(pos[:, 3:])
        nu = _unit(np.cross(fr_d.u[:, 0], fr_d.u[:, 1]))  # the reference plane's normal
        h = _unit(np.cross(_Z, nu))  # its horizontal axis, the tilt's
        fr = cable_frames(X[:, 3:])
        u_dot = fr.u_phi * X_dot[:, 3::2, None] + fr.u_theta * X_dot[:, 4::2, None]
        gamma, gamma_dot = _tilt(fr.u, u_dot, nu, h)
        s = np.array([np.einsum("na,na->n", nu, X[:, :3] - pos[:, :3]),
                      np.einsum("na,na->n", nu, X_dot[:, :3] - vel[:, :3]),
                      g * np.tan(gamma) - np.einsum("na,na->n", nu, acc[:, :3]),
                      g * gamma_dot / np.cos(gamma) ** 2])
        snap = -self._chain @ s
        # s'''' = g sec^2 gamma (gammaddot + 2 tan gamma gammadot^2), solved for gammaddot.
        gamma_ddot = snap * np.cos(gamma) ** 2 / g - 2.0 * np.tan(gamma) * gamma_dot**2
        tilted = _tilted_reference(pos, vel, acc, h, gamma, gamma_dot, gamma_ddot)
        X_ddot = super()._commanded_acceleration(X, X_dot, *tilted)
        # The load along nu accelerates as the measured plane lets it:
        # nu_m . (m_p (xddot_p - g) - w_e) = 0 (w_e = 0 here), W t in span(u_1, u_2).
        nu_m = np.cross(fr.u[:, 0], fr.u[:, 1])
        in_plane = X_ddot[:, :3] - nu * np.einsum("na,na->n", nu, X_ddot[:, :3])[:, None]
        gravity = np.array([0.0, 0.0, -g])
        along = (np.einsum("na,na->n", nu_m, gravity - in_plane)
                 / np.einsum("na,na->n", nu_m, nu))
        X_ddot[:, :3] = in_plane + nu * along[:, None]
        return X_ddot


def _unit(v: FloatArray) -> FloatArray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _tilt(u: FloatArray, u_dot: FloatArray, nu: FloatArray,
          h: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Tilt gamma (N,), rad, of the plane of u_1, u_2 (N, 2, 3) about h, and its rate.

    The plane's normal nu_m = u_1 x u_2 / |.| turned by gamma about h is
    nu cos(gamma) + (h x nu) sin(gamma); gamma = atan2(nu_m . (h x nu), nu_m . nu).
    """
    normal = np.cross(u[:, 0], u[:, 1])
    normal_dot = np.cross(u_dot[:, 0], u[:, 1]) + np.cross(u[:, 0], u_dot[:, 1])
    side = np.cross(h, nu)
    a, b = (np.einsum("na,na->n", normal, side), np.einsum("na,na->n", normal, nu))
    a_dot = np.einsum("na,na->n", normal_dot, side)
    b_dot = np.einsum("na,na->n", normal_dot, nu)
    return np.arctan2(a, b), (b * a_dot - a * b_dot) / (a**2 + b**2)


def _tilted_reference(pos: FloatArray, vel: FloatArray, acc: FloatArray, h: FloatArray,
                      gamma: FloatArray, gamma_dot: FloatArray, gamma_ddot: FloatArray,
                      ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The reference (N, 7) with its cables turned by gamma about h (rates and accelerations).

    u = R u^d, u_dot = R u_dot^d + gammadot h x u, u_ddot = R u_ddot^d + 2 gammadot h x R
    u_dot^d + gammaddot h x u + gammadot^2 h x (h x u), with R = rot(h, gamma) (h held
    constant); the angles, their rates and accelerations from u as in ``cable_frames``
    (u_phi . u_theta = 0, |u_phi| = sin(theta), |u_theta| = 1).
    """
    fr_d = cable_frames(pos[:, 3:])
    phi_dot, theta_dot = vel[:, 3::2, None], vel[:, 4::2, None]
    phi_ddot, theta_ddot = acc[:, 3::2, None], acc[:, 4::2, None]
    ud_dot = fr_d.u_phi * phi_dot + fr_d.u_theta * theta_dot
    ud_ddot = (fr_d.u_phi * phi_ddot + fr_d.u_theta * theta_ddot + fr_d.u_pp * phi_dot**2
               + fr_d.u_tt * theta_dot**2 + 2.0 * fr_d.u_pt * phi_dot * theta_dot)
    half = 0.5 * gamma[:, None]
    rot = quats_to_rots(np.concatenate([np.cos(half), np.sin(half) * h], axis=1))
    hh = h[:, None, :]
    u = _turned(rot, fr_d.u)
    Ru_dot = _turned(rot, ud_dot)
    gd, gdd = gamma_dot[:, None, None], gamma_ddot[:, None, None]
    u_dot = Ru_dot + gd * np.cross(hh, u)
    u_ddot = (_turned(rot, ud_ddot) + 2.0 * gd * np.cross(hh, Ru_dot) + gdd * np.cross(hh, u)
              + gd**2 * np.cross(hh, np.cross(hh, u)))
    phi = np.arctan2(u[..., 1], u[..., 0])
    theta = np.arctan2(np.hypot(u[..., 0], u[..., 1]), u[..., 2])
    fr = cable_frames(np.stack([phi, theta], axis=-1).reshape(len(pos), -1))
    sin2 = np.sin(theta) ** 2
    rates = np.stack([np.einsum("nia,nia->ni", fr.u_phi, u_dot) / sin2,
                      np.einsum("nia,nia->ni", fr.u_theta, u_dot)], axis=-1)
    p_dot, t_dot = rates[..., 0, None], rates[..., 1, None]
    rest = u_ddot - (fr.u_pp * p_dot**2 + fr.u_tt * t_dot**2 + 2.0 * fr.u_pt * p_dot * t_dot)
    accels = np.stack([np.einsum("nia,nia->ni", fr.u_phi, rest) / sin2,
                       np.einsum("nia,nia->ni", fr.u_theta, rest)], axis=-1)
    angles = np.stack([phi, theta], axis=-1)

    def joined(ref: FloatArray, new: FloatArray) -> FloatArray:
        return np.concatenate([ref[:, :3], new.reshape(len(ref), -1)], axis=1)

    return joined(pos, angles), joined(vel, rates), joined(acc, accels)


def _turned(rot: FloatArray, v: FloatArray) -> FloatArray:
    """Vectors v (N, n, 3) turned by rot (N, 3, 3)."""
    return np.einsum("nab,nib->nia", rot, v)
