"""ACTS geometry: cable unit vectors and angles, the wrench matrix, angle errors.

Pure numpy; conventions as in :mod:`multilift.envs.models.acts` (ACTS paper, "Geometric
Modelling"): ``u_i = [cos(phi_i) sin(theta_i), sin(phi_i) sin(theta_i), cos(theta_i)]``
from the load to quadrotor i, ``C = [phi_1, theta_1, phi_2, theta_2, phi_3, theta_3]``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

# Below SINGULAR_TOL, sin(theta_i) (a vertical cable) or |det W| (coplanar cables) is singular.
from multilift.envs.models.compiled_coordinates import SINGULAR_TOL
from multilift.envs.models.rotations import wrap_angle

FloatArray = NDArray[np.float64]


def _array(value: ArrayLike, shape: tuple[int, ...], name: str) -> FloatArray:
    """Return ``value`` as a float array of ``shape``, or raise ``ValueError`` naming it."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    return arr


def _trailing(value: ArrayLike, shape: tuple[int, ...], name: str) -> FloatArray:
    """Like :func:`_array` but allowing leading batch dimensions: (..., *shape)."""
    arr = np.asarray(value, dtype=float)
    if arr.shape[arr.ndim - len(shape):] != shape:
        raise ValueError(f"{name} must have shape (..., {', '.join(map(str, shape))}), "
                         f"got {arr.shape}")
    return arr


def _split_angles(C: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Split C = [phi_1, theta_1, ...] (..., 2n) into phi (..., n) and theta (..., n), rad.

    The ACTS has n = 3 (C of 6); a cable team any n.
    """
    angles = np.asarray(C, dtype=float)
    if angles.ndim == 0 or angles.shape[-1] % 2 or angles.shape[-1] == 0:
        raise ValueError(f"C must have shape (..., 2n): (phi_i, theta_i) per cable, got "
                         f"{angles.shape}")
    return angles[..., 0::2], angles[..., 1::2]


def state_error(X_d: ArrayLike, X: ArrayLike) -> FloatArray:
    """Tracking error e = X_d - X (..., 9), with the azimuth errors wrapped to (-pi, pi].

    Args:
        X_d: Desired coordinates [x_p (m), C (rad)] (9,) or a batch (..., 9).
        X: Actual coordinates (9,) or (..., 9), broadcast against ``X_d``.

    Returns:
        The error (..., 9): m for the load position, rad for the cable angles.
    """
    e = _trailing(X_d, (9,), "X_d") - _trailing(X, (9,), "X")
    e[..., 3::2] = wrap_angle(e[..., 3::2])
    return e


class CableFrames(NamedTuple):
    """Each cable's unit vector u_i and its first and second angle derivatives.

    Every field is (..., n, 3), one row per cable (n = 3 for the ACTS): u, du/dphi,
    du/dtheta, d2u/dphi2, d2u/dtheta2, d2u/dphi dtheta.
    """

    u: FloatArray
    u_phi: FloatArray
    u_theta: FloatArray
    u_pp: FloatArray
    u_tt: FloatArray
    u_pt: FloatArray


def cable_frames(C: ArrayLike) -> CableFrames:
    """:class:`CableFrames` of the cable angles C (..., 2n), from one set of sines, cosines."""
    phi, theta = _split_angles(C)
    cp, sp, ct, st = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
    zero = np.zeros_like(cp)
    rows = np.array([
        [cp * st, sp * st, ct],  # u
        [-sp * st, cp * st, zero],  # du/dphi
        [cp * ct, sp * ct, -st],  # du/dtheta
        [-cp * st, -sp * st, zero],  # d2u/dphi2
        [-cp * st, -sp * st, -ct],  # d2u/dtheta2
        [-sp * ct, cp * ct, zero],  # d2u/dphi dtheta
    ])  # (6 fields, 3 components, ..., 3 cables)
    rows = np.moveaxis(rows, 1, -1)
    return CableFrames(*rows)


def unit_vectors(C: ArrayLike) -> FloatArray:
    """Cable unit vectors u_i from the load to quadrotor i, one per row (..., 3, 3).

    Args:
        C: Cable angles [phi_1, theta_1, phi_2, theta_2, phi_3, theta_3] (..., 6), rad.
    """
    phi, theta = _split_angles(C)
    st = np.sin(theta)
    return np.stack([np.cos(phi) * st, np.sin(phi) * st, np.cos(theta)], axis=-1)


def cable_angles(quad_pos: ArrayLike, load_pos: ArrayLike) -> FloatArray:
    """Cable angles C (..., 6), rad, from measured positions (paper, Geometric Modelling).

    theta_i = atan2(||r_i,xy||, r_iz) and phi_i = atan2(r_iy, r_ix) with
    r_i = x_i - x_p. For a taut cable (||r_i|| = l_i) theta_i equals the paper's
    acos((x_iz - x_pz) / l_i); measuring the length keeps it defined under noise, slack
    or a wrong nominal length, and accurate near the vertical.

    Args:
        quad_pos: Quadrotor positions x_i (..., 3, 3), m.
        load_pos: Load position x_p (..., 3), m.

    Returns:
        C (..., 6), rad.
    """
    r = (_trailing(quad_pos, (3, 3), "quad_pos")
         - _trailing(load_pos, (3,), "load_pos")[..., None, :])
    phi = np.arctan2(r[..., 1], r[..., 0])
    theta = np.arctan2(np.hypot(r[..., 0], r[..., 1]), r[..., 2])
    return np.stack([phi, theta], axis=-1).reshape(r.shape[:-2] + (6,))


def wrench_matrix(C: ArrayLike) -> FloatArray:
    """Wrench matrix W = [u_1 u_2 u_3] (..., 3, 3) of the point-mass load (paper, load dynamics)."""
    return np.swapaxes(unit_vectors(C), -1, -2)


def _check_cables_not_vertical(C: ArrayLike) -> None:
    """Raise ``ValueError`` where a cable is vertical: phi_i is undefined and J singular."""
    _, theta = _split_angles(C)
    vertical = np.flatnonzero(np.abs(np.sin(theta)) < SINGULAR_TOL)
    if vertical.size:
        raise ValueError(
            f"cable(s) {(vertical + 1).tolist()} vertical (sin(theta) = 0): phi is "
            "undefined and the kinematic Jacobian J is singular"
        )


def _check_cables_not_coplanar(C: ArrayLike) -> None:
    """Raise ``ValueError`` when the cables are coplanar: W (and so J) is singular."""
    wrench_matrix_inverse(unit_vectors(C))


def _copy_prefix(flat_index: int, batch: tuple[int, ...]) -> str:
    """``"copy e: "`` naming a batch element for an error message; ``""`` unbatched."""
    if not batch:
        return ""
    index = tuple(int(i) for i in np.unravel_index(flat_index, batch))
    return f"copy {index[0] if len(index) == 1 else index}: "


def wrench_matrix_inverse(u: FloatArray) -> FloatArray:
    """W^{-1} (..., 3, 3) of the cable unit vectors u (rows, (..., 3, 3)).

    Raises:
        ValueError: when the cables are coplanar (W singular), naming the first such copy.
    """
    W = np.swapaxes(u, -1, -2)
    singular = np.abs(np.linalg.det(W)) < SINGULAR_TOL
    if np.any(singular):
        where = _copy_prefix(int(np.flatnonzero(singular)[0]), W.shape[:-2])
        raise ValueError(
            f"{where}cables are coplanar: the wrench matrix W is singular, so the tensions "
            "and the kinematic Jacobian J are undefined"
        )
    return np.asarray(np.linalg.inv(W), dtype=np.float64)
