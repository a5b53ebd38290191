"""The bounds (12)-(14) of Theorem 1 along a planned trajectory, eq. (21).

Exact bounds for a given pair of true and nominal models, and bounds over sampled true
systems within a relative uncertainty (cable lengths and anchors) of the nominal one;
they feed :func:`multilift.controllers.hinf_tuning.tune_hinf_gain`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from multilift.controllers.hinf_tuning import DIM, Bounds
from multilift.envs.models.flycrane import FlyCraneModel

FloatArray = NDArray[np.float64]


def _trajectory(q_traj: ArrayLike, q_dot_traj: ArrayLike) -> tuple[FloatArray, FloatArray]:
    qs = np.atleast_2d(np.asarray(q_traj, dtype=float))
    qds = np.atleast_2d(np.asarray(q_dot_traj, dtype=float))
    if qs.ndim != 2 or qs.shape[1] != DIM or qs.shape != qds.shape or len(qs) == 0:
        raise ValueError(
            f"q_traj and q_dot_traj must both be (T, 9), got {qs.shape} and {qds.shape}"
        )
    return qs, qds


def trajectory_bounds(
    model_true: FlyCraneModel,
    model_nominal: FlyCraneModel,
    q_traj: ArrayLike,
    q_dot_traj: ArrayLike,
) -> Bounds:
    """The bounds (21) along a planned trajectory q_d(t), for one true system.

    delta^2 = max ||dJ^T dJ|| with dJ = J_hat - J (4), iota^2 = min lambda_min(J^T J),
    rho^2 = max ||J_dot^T J_dot||, J and J_dot of the true model, J_hat of the nominal.
    These are the extremes over the samples; (21) asks for strictly looser values.

    Args:
        model_true: The system as it is (simulator, perturbed parameters).
        model_nominal: The model the controller uses (J_hat).
        q_traj: Desired configurations (T, 9).
        q_dot_traj: Their rates (T, 9).
    """
    qs, qds = _trajectory(q_traj, q_dot_traj)
    jac = np.stack([model_true.jacobian(q) for q in qs])
    d_jac = np.stack([model_nominal.jacobian(q) for q in qs]) - jac
    jac_dot = np.stack([model_true.jacobian_dot(q, qd) for q, qd in zip(qs, qds, strict=True)])
    # ||M^T M|| = sigma_max(M)^2 and lambda_min(J^T J) = sigma_min(J)^2.
    sv_d_jac = np.linalg.svd(d_jac, compute_uv=False)
    sv_jac = np.linalg.svd(jac, compute_uv=False)
    sv_jac_dot = np.linalg.svd(jac_dot, compute_uv=False)
    return Bounds(
        float(np.max(sv_d_jac[:, 0]) ** 2),
        float(np.min(sv_jac[:, -1]) ** 2),
        float(np.max(sv_jac_dot[:, 0]) ** 2),
    )


def _perturbed_models(
    model: FlyCraneModel,
    rel: float,
    samples: int,
    rng: np.random.Generator,
    independent_lengths: bool,
) -> list[FlyCraneModel]:
    """The nominal model, all cables scaled by 1 +- rel, and random perturbations.

    Lengths: l (1 + rel u), u uniform in [-1, 1], one u for all cables or one per cable.
    Anchors: b + rel |b| v, v uniform in the unit disc of the load plane (the model
    keeps its anchors planar).
    """
    models = [model, model.with_cable_length_scale(1 + rel), model.with_cable_length_scale(1 - rel)]
    n = len(model.anchors)
    for _ in range(samples):
        u = rng.uniform(-1.0, 1.0, n if independent_lengths else 1)
        radius, angle = np.sqrt(rng.uniform(0.0, 1.0, n)), rng.uniform(0.0, 2 * np.pi, n)
        shift = np.zeros_like(model.anchors)
        shift[:, 0], shift[:, 1] = radius * np.cos(angle), radius * np.sin(angle)
        scale = rel * np.linalg.norm(model.anchors, axis=1, keepdims=True)
        models.append(
            model.with_parameters(
                anchors=model.anchors + scale * shift, lengths=model.lengths * (1 + rel * u)
            )
        )
    return models


def uncertainty_bounds(
    model: FlyCraneModel,
    q_traj: ArrayLike,
    q_dot_traj: ArrayLike,
    rel_uncertainty: float = 0.10,
    samples: int = 32,
    seed: int | None = 0,
    independent_lengths: bool = False,
) -> Bounds:
    """Bounds (21) over sampled true systems within ``rel_uncertainty`` of ``model``.

    The true system is unknown: its cable lengths and anchors are sampled within the
    given relative error of the nominal ``model`` (which gives J_hat); the result is the
    worst case over the samples, the nominal itself and all cables scaled by 1 +- rel
    (the paper's +10% cable experiment): max delta^2, min iota^2, max rho^2.

    By default the cables share one length error (cut and measured together, as in the
    paper's experiment); ``samples=0`` keeps only that common +-rel. For the shipped
    Fly-Crane along a 40 s quintic from home to the paper's final configuration, a common
    10% gives delta^2 = 0.052 (the paper's is 0.055); adding 10% anchor errors (4 cm)
    raises it to about 0.07, and independent per-cable errors of 10%
    (``independent_lengths``), which unbalance each pair's triangle, to 0.3-0.6: both are
    beyond what (17) certifies at k_R = 15.

    Args:
        model: Nominal model (J_hat).
        q_traj: Desired configurations (T, 9).
        q_dot_traj: Their rates (T, 9).
        rel_uncertainty: Relative size of the parameter errors (0.10 = 10%).
        samples: Number of random perturbations.
        seed: Seed of the sampling.
        independent_lengths: One length error per cable instead of a common one.

    Raises:
        ValueError: if ``rel_uncertainty`` is not in [0, 1) or ``samples`` < 0, or a
            perturbed cable pair cannot close its triangle.
    """
    if not 0.0 <= rel_uncertainty < 1.0:
        raise ValueError(f"rel_uncertainty must be in [0, 1), got {rel_uncertainty!r}")
    if samples < 0:
        raise ValueError(f"samples must be >= 0, got {samples!r}")
    rng = np.random.default_rng(seed)
    candidates = _perturbed_models(model, rel_uncertainty, samples, rng, independent_lengths)
    per_model = [trajectory_bounds(m, model, q_traj, q_dot_traj) for m in candidates]
    return Bounds(
        max(b.delta2 for b in per_model),
        min(b.iota2 for b in per_model),
        max(b.rho2 for b in per_model),
    )
