"""Feedback scaled down so that each quadrotor keeps thrust for its attitude loop.

A thrust vector at a quadrotor's maximum puts every rotor at its limit: no differential
thrust is left to turn the quadrotor, so its thrust direction stops following the
command while the outer loop's errors, and its feedback, grow. The outer loop's command
``f = f_ff + f_fb`` (the feedforward of the reference, the feedback of the errors) is
therefore flown as ``f_ff + k f_fb`` with the largest ``k`` in [0, 1] that keeps every
``|f_i|`` within ``min(max_thrust, max(cap, |f_ff,i| + headroom))``: the cap (the
maximum thrust less a reserve) while the reference leaves room under it, and always at
least ``headroom`` above the reference's own thrust, so that a heavy load, whose
reference alone needs more than the cap, is still held and corrected.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def limit_feedback(feedforward: NDArray[np.float64], commanded: NDArray[np.float64],
                   cap: NDArray[np.float64], max_thrust: NDArray[np.float64],
                   headroom: float) -> NDArray[np.float64]:
    """``feedforward + k (commanded - feedforward)``, the largest k in [0, 1] within bounds.

    Quadrotor i's bound is ``min(max_thrust_i, max(cap_i, |feedforward_i| + headroom))``;
    ``|f_i(k)|^2`` is a quadratic in k, so each bound gives its k in closed form and the
    smallest is kept (one k for all: the feedback keeps its direction in the team's
    coordinates). A feedforward beyond ``max_thrust`` gives k = 0 at most (the env clips
    it, as it would without this).

    Args:
        feedforward: Thrust vectors of the reference alone (n, 3), N.
        commanded: Thrust vectors with the feedback (n, 3), N.
        cap: Largest thrust each quadrotor should be asked (n,), N.
        max_thrust: Each quadrotor's maximum thrust (n,), N.
        headroom: Thrust (N) the feedback may always add to the reference's own.

    Returns:
        The thrust vectors (n, 3), N; ``commanded`` itself where it is within the bounds.
    """
    f0 = np.asarray(feedforward, dtype=float)
    f1 = np.asarray(commanded, dtype=float)
    bound = np.minimum(max_thrust, np.maximum(cap, np.linalg.norm(f0, axis=-1) + headroom))
    over = np.linalg.norm(f1, axis=-1) > bound
    if not over.any():
        return f1
    d = f1 - f0
    a = np.einsum("ij,ij->i", d, d)[over]
    b = 2.0 * np.einsum("ij,ij->i", f0, d)[over]
    c = np.einsum("ij,ij->i", f0, f0)[over] - bound[over] ** 2  # <= 0 while f0 is inside
    # The root of a k^2 + b k + c = 0 in [0, 1] (a > 0 unless f1 is f0 to rounding).
    root = -b + np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))
    k = np.divide(root, 2.0 * a, out=np.ones_like(a), where=a > 1e-12)
    return f0 + float(np.clip(k.min(), 0.0, 1.0)) * d
