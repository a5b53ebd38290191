"""The Fly-Crane H-infinity gain of Theorem 1 as a report (``multilift tune``).

:func:`tune_report` solves (20) with :func:`multilift.controllers.hinf_tuning.tune_hinf_gain`
and returns a JSON-ready dict; :mod:`multilift.evaluation.text_reports` renders it as text.
"""

from __future__ import annotations

from typing import Any

from multilift.controllers.hinf_tuning import gamma_is_certified, tune_hinf_gain
from multilift.evaluation.paper_tables import FLYCRANE_PAPER_BOUNDS, FLYCRANE_PAPER_RESULT

#: The paper prints k_q = 0.38, two decimals: a tuned k_q "matches" it within half a unit
#: of the last printed digit.
PAPER_K_Q_TOLERANCE = 0.005
#: Relative tolerance under which the inputs count as the paper's bounds.
_SAME_INPUT_RTOL = 1e-12


def tune_report(
    delta2: float = FLYCRANE_PAPER_BOUNDS["delta2"], iota2: float = FLYCRANE_PAPER_BOUNDS["iota2"],
    rho2: float = FLYCRANE_PAPER_BOUNDS["rho2"], k_r: float = FLYCRANE_PAPER_BOUNDS["k_r"],
) -> dict[str, Any]:
    """Tune k_q for the given bounds (12)-(14) and velocity gain k_R (1/s).

    Returns:
        ``k_q`` (1/s), ``gamma`` (LMI (19) as printed), ``gamma_proof`` (gamma / 2, the
        proof's own coupling), the inputs ``delta2``, ``iota2``, ``rho2``, ``k_r``, the
        LMI scalars ``q`` and ``q_k``, the solver ``status`` and ``solver``, the
        numerically checked LMI ``margin``, and the verdicts, each computed here:
        ``inputs_are_paper_bounds`` (the inputs equal the paper's Sec. IV values),
        ``paper_k_q`` and ``paper_gamma`` (what the paper reports), ``k_q_tolerance``
        (:data:`PAPER_K_Q_TOLERANCE`), ``k_q_matches_paper`` (|k_q - paper_k_q| <=
        k_q_tolerance), ``gamma_1_certified`` (whether (16)-(17) are feasible with
        gamma <= 1 for some k_q, a feasibility problem solved apart from (20)) and
        ``paper_gamma_reproduced`` (``gamma_1_certified`` and gamma within 1% of the
        paper's).

    Raises:
        InfeasibleBoundsError: (a ``ValueError``) if Theorem 1 certifies no gain.
    """
    res = tune_hinf_gain(delta2, iota2, rho2, k_r)
    inputs = {"delta2": res.delta2, "iota2": res.iota2, "rho2": res.rho2, "k_r": res.k_r}
    paper_k_q, paper_gamma = FLYCRANE_PAPER_RESULT["k_q"], FLYCRANE_PAPER_RESULT["gamma"]
    gamma_1 = gamma_is_certified(1.0, delta2, iota2, rho2, k_r)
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
        "inputs_are_paper_bounds": all(
            abs(inputs[k] - v) <= _SAME_INPUT_RTOL * max(1.0, abs(v))
            for k, v in FLYCRANE_PAPER_BOUNDS.items()
        ),
        "paper_k_q": paper_k_q,
        "paper_gamma": paper_gamma,
        "k_q_tolerance": PAPER_K_Q_TOLERANCE,
        "k_q_matches_paper": bool(abs(res.k_q - paper_k_q) <= PAPER_K_Q_TOLERANCE),
        "gamma_1_certified": bool(gamma_1),
        "paper_gamma_reproduced": bool(
            gamma_1 and abs(res.gamma - paper_gamma) <= 0.01 * paper_gamma
        ),
    }
