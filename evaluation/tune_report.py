"""The Fly-Crane H-infinity gain of Theorem 1 as a report (``multilift tune``).

:func:`tune_report` solves (20) with :func:`multilift.controllers.hinf_tuning.tune_hinf_gain`
and returns a JSON-ready dict; :func:`format_tune_report` renders it as text, beside the
seed's published k_q = 0.38, gamma = 1 when the bounds are the seed's.
"""

from __future__ import annotations

from typing import Any

from multilift.controllers.hinf_tuning import tune_hinf_gain

#: The seed's bounds and velocity gain (Sec. IV) and what it reports for them.
SEED_BOUNDS = {"delta2": 0.055, "iota2": 0.078, "rho2": 0.01, "k_r": 15.0}
SEED_RESULT = {"k_q": 0.38, "gamma": 1.0}


def tune_report(
    delta2: float = 0.055, iota2: float = 0.078, rho2: float = 0.01, k_r: float = 15.0
) -> dict[str, Any]:
    """Tune k_q for the given bounds (12)-(14) and velocity gain k_R (1/s).

    Returns:
        ``k_q`` (1/s), ``gamma`` (LMI (19) as printed), ``gamma_proof`` (gamma / 2, the
        proof's own coupling), the inputs ``delta2``, ``iota2``, ``rho2``, ``k_r``, the
        LMI scalars ``q`` and ``q_k``, the solver ``status`` and ``solver``, and the
        numerically checked LMI ``margin``.

    Raises:
        InfeasibleBoundsError: (a ``ValueError``) if Theorem 1 certifies no gain.
    """
    res = tune_hinf_gain(delta2, iota2, rho2, k_r)
    return {
        "k_q": res.k_q,
        "gamma": res.gamma,
        "gamma_proof": res.gamma_proof,
        "delta2": res.delta2,
        "iota2": res.iota2,
        "rho2": res.rho2,
        "k_r": res.k_r,
        "q": res.q,
        "q_k": res.q_k,
        "status": res.status,
        "solver": res.solver,
        "margin": res.margin,
    }


def format_tune_report(d: dict[str, Any]) -> str:
    """Render a :func:`tune_report` dict as a few lines of text."""
    lines = [
        "Fly-Crane H-infinity gain (Theorem 1, problem (20))",
        f"  bounds: delta^2 = {d['delta2']:g}, iota^2 = {d['iota2']:g}, "
        f"rho^2 = {d['rho2']:g}, k_R = {d['k_r']:g} 1/s",
        f"  k_q   = {d['k_q']:.4f} 1/s",
        f"  gamma = {d['gamma']:.4f}  (LMI (19) as printed; the proof's coupling gives "
        f"{d['gamma_proof']:.4f})",
        f"  solver {d['solver']}: {d['status']}, LMI margin {d['margin']:.2e}",
    ]
    if all(abs(d[k] - v) <= 1e-12 * max(1.0, abs(v)) for k, v in SEED_BOUNDS.items()):
        lines += [
            f"  seed reports k_q = {SEED_RESULT['k_q']:g}, gamma = {SEED_RESULT['gamma']:g}: "
            "k_q matches; no gain reaches gamma = 1",
            "  under (16)-(17) with these bounds (gamma is not reproduced).",
        ]
    return "\n".join(lines)
