"""Feedback scaled down so that each quadrotor keeps thrust for its attitude loop.

A thrust vector at a quadrotor's maximum puts every rotor at its limit: no differential
thrust is left to turn the quadrotor, so its thrust direction stops following the
command while the outer loop's errors, and its feedback, grow. The outer loop's command
``f = f_ff + f_fb`` (the feedforward of the reference, the feedback of the errors) is
therefore flown as ``f_ff + k f_fb`` with the largest ``k`` in [0, 1] that keeps every
``|f_i|`` within its cap (the maximum thrust less a reserve): the feedback gives way, the
reference's own thrust never does (where it needs more than the cap, the cap is raised
to it, so a heavy load is still held at the full thrust).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def limit_feedback(feedforward: NDArray[np.float64], commanded: NDArray[np.float64],
                   cap: NDArray[np.float64]) -> NDArray[np.float64]:
    """``feedforward + k (commanded - feedforward)``, the largest k in [0, 1] within the cap.

    Each quadrotor's bound is ``max(cap_i, |feedforward_i|)``; ``|f_i(k)|^2`` is a
    quadratic in k, so each bound gives its k in closed form and the smallest is kept
    (one k for all: the feedback keeps its direction in the team's coordinates).

    Args:
        feedforward: Thrust vectors of the reference alone (n, 3), N.
        commanded: Thrust vectors with the feedback (n, 3), N.
        cap: Largest thrust each quadrotor should be asked (n,), N.

    Returns:
        The thrust vectors (n, 3), N; ``commanded`` itself where it is within the bounds.
    """
    f0 = np.asarray(feedforward, dtype=float)
    f1 = np.asarray(commanded, dtype=float)
    bound = np.maximum(np.asarray(cap, dtype=float), np.linalg.norm(f0, axis=-1))
    over = np.linalg.norm(f1, axis=-1) > bound
    if not over.any():
        return f1
    d = f1 - f0
    a = np.einsum("ij,ij->i", d, d)[over]
    b = 2.0 * np.einsum("ij,ij->i", f0, d)[over]
    c = np.einsum("ij,ij->i", f0, f0)[over] - bound[over] ** 2  # <= 0: f0 is inside
    # The root of a k^2 + b k + c = 0 in [0, 1] (a > 0 unless f1 is f0 to rounding).
    root = -b + np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))
    k = np.divide(root, 2.0 * a, out=np.ones_like(a), where=a > 1e-12)
    return f0 + float(np.clip(k.min(), 0.0, 1.0)) * d
