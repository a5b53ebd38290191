"""Success of a recovery scenario (``task.harsh_start``): on target for the last 2 s.

A run recovers if it does not crash and, over the last :data:`RECOVERY_HOLD_S` of the
episode, the load stays within :data:`RECOVERY_POSITION_M` of its target and, for a rigid
load (the Fly-Crane's platform, a cable team's plate), its attitude within
:data:`RECOVERY_ATTITUDE_DEG` of the target's (the angle of the rotation between them).
In a recovery scenario this is the run's ``success``; the recovery rate of a row is the
fraction of its seeds that recover.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from multilift.envs.models.flycrane import rotation_from_euler

FloatArray = NDArray[np.float64]

#: Largest load distance from its target (m) over the final window.
RECOVERY_POSITION_M = 0.05
#: Largest rigid-load attitude error (deg) over the final window.
RECOVERY_ATTITUDE_DEG = 5.0
#: The final window (s): the run must hold the target over its last this many seconds.
RECOVERY_HOLD_S = 2.0


def attitude_error_deg(reference_eta: FloatArray, actual_eta: FloatArray) -> FloatArray:
    """Angle (deg) of the rotation from the reference attitude to the actual one.

    Args:
        reference_eta: Reference ZYX Euler angles (..., 3), rad.
        actual_eta: Actual ZYX Euler angles (..., 3), rad.

    Returns:
        arccos((tr(R_d^T R) - 1) / 2) in degrees, shape (...).
    """
    rel = np.swapaxes(rotation_from_euler(reference_eta), -1, -2) @ rotation_from_euler(
        actual_eta)
    cos = (np.trace(rel, axis1=-2, axis2=-1) - 1.0) / 2.0
    return np.rad2deg(np.arccos(np.clip(cos, -1.0, 1.0)))


def recovery_metrics(time: FloatArray, position_error_m: FloatArray,
                     attitude_error: FloatArray | None, crashed: bool) -> dict[str, Any]:
    """The recovery metrics of one run.

    Args:
        time: Time of each recorded period (s), increasing.
        position_error_m: Load distance from its target at each period (m).
        attitude_error: Rigid-load attitude error at each period (deg); ``None`` for a
            point-mass load.
        crashed: Whether the episode terminated (any ``info["termination"]`` but the
            time limit).

    Returns:
        ``recovered`` (no crash, on target over the last :data:`RECOVERY_HOLD_S`),
        ``recovery_time_s`` (from when the run stays on target to its end; ``None`` if it
        ends off target or crashed), ``final_max_position_error_m`` and
        ``final_max_attitude_error_deg`` (the largest errors over the final window;
        the latter ``None`` for a point-mass load).
    """
    t = np.asarray(time, dtype=float)
    pos = np.asarray(position_error_m, dtype=float)
    att = None if attitude_error is None else np.asarray(attitude_error, dtype=float)
    out: dict[str, Any] = {"recovered": False, "recovery_time_s": None,
                           "final_max_position_error_m": None,
                           "final_max_attitude_error_deg": None}
    if t.size == 0 or t[-1] < RECOVERY_HOLD_S:
        return out
    final = t >= t[-1] - RECOVERY_HOLD_S - 1e-9
    out["final_max_position_error_m"] = float(np.max(pos[final]))
    on = pos <= RECOVERY_POSITION_M
    if att is not None:
        out["final_max_attitude_error_deg"] = float(np.max(att[final]))
        on &= att <= RECOVERY_ATTITUDE_DEG
    off = np.flatnonzero(~on)
    if not crashed and on[-1]:
        out["recovery_time_s"] = float(t[off[-1] + 1]) if off.size else float(t[0])
    out["recovered"] = bool(not crashed and np.all(on[final]))
    return out


def off_target_text(metrics: dict[str, Any]) -> str | None:
    """Why a run that did not crash did not recover (``None`` if it recovered).

    Args:
        metrics: The run's :func:`recovery_metrics`.
    """
    if metrics["recovered"]:
        return None
    pos = metrics["final_max_position_error_m"]
    if pos is None:
        return f"shorter than the {RECOVERY_HOLD_S:g} s final window"
    att = metrics["final_max_attitude_error_deg"]
    limits = f"{RECOVERY_POSITION_M * 1e3:.0f} mm" + (
        "" if att is None else f" / {RECOVERY_ATTITUDE_DEG:g} deg")
    found = f"{pos * 1e3:.0f} mm" + ("" if att is None else f", {att:.1f} deg")
    return f"off target (> {limits}) in the last {RECOVERY_HOLD_S:g} s: max {found}"
