"""A cable team that has lost one quadrotor: the live team, its shape and its margin.

Pure numpy over :mod:`multilift.envs.models.wrench`. When quadrotor ``lost`` of a team
with one cable each fails (no thrust), it hangs from its cable as dead weight: the load is
then held by the n - 1 live cables, with the failed cable's pull ``t_f u_f`` acting on the
load as an external force (statically, hanging straight below: the failed quadrotor's
weight ``m_f g``). The capacity margin of the live team is the ACTS paper's gamma
(wrench set eq. (3), hyperplane shifting) of the live cables' wrench set with that
external force, :func:`live_margin`.

At the home shape, a team of four that loses one is left with three cables of which one
is opposite the gap: the horizontal balance leaves it no tension, so gamma is 0 at best.
:func:`respread_azimuths` gives the shape the live team can fly to instead, its cables
spread evenly in azimuth at the same cable angle, symmetric about the lost cable's
opposite; :func:`static_margin_after_loss` is the margin of either shape before a flight.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike, NDArray

from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.wrench import margin_from_directions

FloatArray = NDArray[np.float64]


def _check_team(model: CableSystemModel, lost: int) -> None:
    """Refuse what is not a point-load team of four or more with one cable each."""
    if model.d != 3 or model.m != model.n or np.any(model.cable_quad != np.arange(model.n)):
        raise ValueError("a lost quadrotor's margin needs a point-mass load with one cable "
                         "per quadrotor (cable i on quadrotor i)")
    if not 0 <= lost < model.n:
        raise ValueError(f"lost={lost}: the team has {model.n} quadrotors (0..{model.n - 1})")
    if model.n < 4:
        raise ValueError(f"a team of {model.n} cannot lose a quadrotor: its {model.n - 1} "
                         "live cables span a plane at most (n >= 4 needed)")


def live_team(model: CableSystemModel, lost: int) -> CableSystemModel:
    """The team without quadrotor ``lost`` and its cable (n - 1 quadrotors and cables).

    Raises:
        ValueError: for a team that is not a point load with one cable each, or a bad index.
    """
    _check_team(model, lost)
    keep = np.delete(np.arange(model.n), lost)
    return dataclasses.replace(
        model, n=model.n - 1, m=model.m - 1, quad_mass=model.quad_mass[keep],
        max_thrust=model.max_thrust[keep], min_thrust=model.min_thrust[keep],
        cable_quad=np.arange(model.n - 1, dtype=np.int64), anchors=model.anchors[keep],
        lengths=model.lengths[keep])


def respread_azimuths(azimuths: ArrayLike, lost: int) -> FloatArray:
    """Azimuths (n - 1,) rad of the live cables spread evenly, in the team's order.

    The live cables keep their order around the load and are placed 2 pi / (n - 1) apart,
    symmetric about the azimuth opposite the lost cable's (``azimuths[lost] + pi``); each
    is returned within pi of its present azimuth (so references do not wrap).

    Args:
        azimuths: The cables' azimuths phi_i (n,), rad, ordered around the load.
        lost: Index of the lost cable.
    """
    phi = np.asarray(azimuths, dtype=float)
    n = phi.size
    k = np.arange(n - 1)
    spread = phi[lost] + np.pi + 2.0 * np.pi * (k - (n - 2) / 2.0) / (n - 1)
    live = np.delete(phi, lost)
    return live + np.angle(np.exp(1j * (spread - live)))


def cable_directions(azimuths: ArrayLike, cable_angle: ArrayLike) -> FloatArray:
    """Unit cable vectors u_i (k, 3), load to quadrotor, at azimuths phi and angles theta (rad).

    The ACTS paper's u = [cos phi sin theta, sin phi sin theta, cos theta].
    """
    phi = np.asarray(azimuths, dtype=float)
    theta = np.broadcast_to(np.asarray(cable_angle, dtype=float), phi.shape)
    return np.stack([np.cos(phi) * np.sin(theta), np.sin(phi) * np.sin(theta),
                     np.cos(theta)], axis=-1)


def live_margin(model: CableSystemModel, lost: int, u_live: ArrayLike,
                dead_force: ArrayLike) -> float:
    """Capacity margin gamma (N) of the live team holding the load, quasi-statically.

    Args:
        model: The whole team (point load, one cable each).
        lost: Index of the failed quadrotor.
        u_live: Unit cable vectors of the live cables (n - 1, 3), load to quadrotor.
        dead_force: Force of the failed quadrotor's cable on the load (3,), N: ``t_f u_f``
            (``[0, 0, -m_f g]`` when it hangs at rest below the load).

    Returns:
        gamma, N (ACTS paper eq. (3), the live cables' wrench set), with the load at rest.
    """
    return margin_from_directions(live_team(model, lost), np.asarray(u_live, dtype=float),
                                  external_wrench=np.asarray(dead_force, dtype=float))


def static_margin_after_loss(model: CableSystemModel, azimuths: ArrayLike,
                             cable_angles: ArrayLike, lost: int, respread: bool = True
                             ) -> float:
    """Gamma (N) after quadrotor ``lost`` fails, before any flight: statics of a shape.

    The failed quadrotor hangs at rest below the load (its cable pulls ``m_f g`` down);
    the live cables keep their angles from the vertical, at their own azimuths
    (``respread=False``: the home shape) or spread evenly (:func:`respread_azimuths`).

    Args:
        model: The whole team (point load, one cable each).
        azimuths: The cables' home azimuths phi_i (n,), rad.
        cable_angles: The cables' home angles from the vertical theta_i (n,) or one, rad.
        lost: Index of the failed quadrotor.
        respread: Whether the live cables are spread evenly.
    """
    phi = np.asarray(azimuths, dtype=float)
    theta = np.delete(np.broadcast_to(np.asarray(cable_angles, dtype=float), phi.shape), lost)
    live = respread_azimuths(phi, lost) if respread else np.delete(phi, lost)
    dead = np.array([0.0, 0.0, -model.quad_mass[lost] * model.gravity])
    return live_margin(model, lost, cable_directions(live, theta), dead)
