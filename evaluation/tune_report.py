"""The Fly-Crane H-infinity gain of Theorem 1 as a report (``multilift tune``).

:func:`tune_report` solves (20) with :func:`multilift.controllers.hinf_tuning.tune_hinf_gain`
and returns a JSON-ready dict; :mod:`multilift.evaluation.text_reports` renders it as text.
"""

from __future__ import annotations

from typing import Any

from multilift.controllers.hinf_tuning import tune_hinf_gain
from multilift.evaluation.seed_tables import FLYCRANE_SEED_BOUNDS


def tune_report(
    delta2: float = FLYCRANE_SEED_BOUNDS["delta2"], iota2: float = FLYCRANE_SEED_BOUNDS["iota2"],
    rho2: float = FLYCRANE_SEED_BOUNDS["rho2"], k_r: float = FLYCRANE_SEED_BOUNDS["k_r"],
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
