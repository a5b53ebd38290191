"""Rotations and angles: the one implementation of each, for numpy and compiled code.

Quaternions are (w, x, y, z), unit, body to world: the rotation's columns are the body
axes in the world frame. Angles are radians, wrapped into (-pi, pi]. The compiled
kernels (onboard loops, step kernel, coordinates) call :func:`quat_to_rot` and
:func:`wrap_angle` directly; the numpy API below calls the same functions.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


@nb.njit(cache=True, inline="always")
def quat_to_rot(w: float, x: float, y: float, z: float, out: np.ndarray) -> None:
    """Write the rotation matrix of the unit quaternion (w, x, y, z) into ``out`` (3, 3)."""
    out[0, 0], out[0, 1], out[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (
        x * z + w * y)
    out[1, 0], out[1, 1], out[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (
        y * z - w * x)
    out[2, 0], out[2, 1], out[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (
        x * x + y * y)


@nb.njit(cache=True)
def _quat_rows_to_rots(quats: np.ndarray, out: np.ndarray) -> None:
    for i in range(quats.shape[0]):
        quat_to_rot(quats[i, 0], quats[i, 1], quats[i, 2], quats[i, 3], out[i])


def quats_to_rots(quat: ArrayLike) -> FloatArray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4), w x y z."""
    q = np.asarray(quat, dtype=float)
    flat = np.ascontiguousarray(q.reshape(-1, 4))
    out = np.empty((flat.shape[0], 3, 3))
    _quat_rows_to_rots(flat, out)
    return out.reshape(q.shape[:-1] + (3, 3))


def rotation_from_quaternion(quat: ArrayLike) -> FloatArray:
    """Quaternion (w, x, y, z) to a rotation matrix (3, 3); it is normalised first.

    Raises:
        ValueError: if the quaternion is not 4 finite numbers of non-zero norm.
    """
    qv = np.asarray(quat, dtype=float)
    norm = np.linalg.norm(qv) if qv.shape == (4,) else 0.0
    if not np.isfinite(norm) or norm < 1e-12:
        raise ValueError(f"load_quat must be 4 finite numbers (w, x, y, z), got {quat!r}")
    return quats_to_rots(qv / norm)


@nb.vectorize(["float64(float64)"], cache=True)
def wrap_angle(angle: float) -> float:  # type: ignore[misc]
    """Wrap an angle (rad) into (-pi, pi] (a ufunc: scalars and arrays, numpy and numba)."""
    return np.pi - (np.pi - angle) % (2.0 * np.pi)


def wrap_angles(err: ArrayLike, mask: ArrayLike) -> FloatArray:
    """Copy of error vectors (..., k) with the entries where ``mask`` is true wrapped."""
    out = np.array(err, dtype=float)
    m = np.asarray(mask, dtype=bool)
    out[..., m] = wrap_angle(out[..., m])
    return out


def quaternion_from_rotation(rot: ArrayLike) -> FloatArray:
    """Unit quaternion (w, x, y, z), w >= 0, of a rotation matrix (3, 3) (Shepperd's method)."""
    r = np.asarray(rot, dtype=float)
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    cands = np.array([trace, r[0, 0], r[1, 1], r[2, 2]])
    k = int(np.argmax(cands))
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + trace)
        q = np.array([0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s,
                      (r[1, 0] - r[0, 1]) / s])
    else:
        i, j, m = k - 1, k % 3, (k + 1) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[m, m])
        q = np.empty(4)
        q[0] = (r[m, j] - r[j, m]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + m] = (r[m, i] + r[i, m]) / s
    q /= np.linalg.norm(q)
    return -q if q[0] < 0 else q
