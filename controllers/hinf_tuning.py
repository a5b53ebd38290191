"""H-infinity tuning of the Fly-Crane gain k_q by the LMIs of Theorem 1 (cvxpy).

Paper: Sanalitra et al., Theorem 1, eqs. (12)-(21). With ``v_R* = J_hat (k_q e_q + q_dot_d)``
(5) and ``u = k_R (v_R* - v_R)`` (6) the configuration error obeys (10),

    e'' = -(k_R k_q I + k_R k_q J^-1 dJ) e - (k_R I + J^-1 J_dot) e' + w,

and the closed loop is stable with ||e_q|| <= gamma ||w|| (15) if the LMIs (16)-(17) hold.
:func:`tune_hinf_gain` solves (20), min gamma^2 subject to (16), (17); gamma^2 is the
variable, so that for fixed (k_R, delta, iota, rho) everything is linear in
(P, F1, F2, G1, G2, q, q_k, gamma^2).

How the garbled symbols of the paper are read (each checked against the proof):

- iota: (13) is lambda_min(J^T J) >= iota^2, i.e. ||J^-1|| <= 1 / iota, so
  ||J^-1 dJ||^2 <= delta^2 / iota^2 and ||J^-1 J_dot||^2 <= rho^2 / iota^2. The "l" in
  the proof's delta^2 / (2 l^2) and rho^2 / (2 l^2), (26)-(28), is iota, as in Xi (19).
  In (22) the factor iota should read 1 / iota.
- Xi_11 of (19) prints ``- k_R q I``; the proof's (28) has ``- e^T q k_R k_q e``, so it
  is ``- k_R q_k I`` (q_k = q k_q). Read literally, k_q would vanish from the stiffness
  term and the optimum degenerates (k_q ~ 1e-8, gamma = 0.13 for the paper's bounds).
- (19) couples w with ``q I`` in blocks (1,3) and (2,3), where the proof's terms
  e^T q w and e'^T q w give ``q/2 I`` in a symmetric quadratic form. We keep the paper's
  ``q I``; the congruence diag(I, I, I/2) maps it to the proof's form with gamma / 2, so
  the feasible (P, F, G, q, q_k) and hence k_q are the same, and the paper's gamma is
  twice the gain the proof certifies (``HinfResult.gamma_proof``).
- "q k" in (17)-(19) is q_k.

Structure: every block of (16)-(17) is a scalar times I_9 once P, F1, F2, G1, G2 are.
This loses nothing: the LMIs are invariant under X -> U^T X U (U orthogonal, all five
matrices at once) and convex, so averaging a solution over the signed permutation
matrices (which gives tr(X)/9 I_9) is again a solution with the same q, q_k, gamma.
The proof also needs it: its step (26) bounds (J^-1 J_dot)^T F1 (J^-1 J_dot) by
rho^2 / iota^2 F1, true for F1 = f1 I only. With scalar blocks the 63 x 63 matrix is
M7 kron I_9 (its eigenvalues are M7's, nine times each), so (17) is the 7 x 7 LMI
M7 < 0 and (16) a 2 x 2 one.
``structure="full"`` solves the 63 x 63 problem with full symmetric matrices instead.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal, NamedTuple

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

DIM = 9
#: Statuses of cvxpy accepted as a solution (the LMIs are then checked numerically).
_SOLVED = ("optimal", "optimal_inaccurate")


class InfeasibleBoundsError(ValueError):
    """Theorem 1 certifies no gain k_q for these bounds and k_R.

    Attributes:
        condition: The LMI that fails, ``"(17)"``.
        cause: What makes it fail: ``"delta"`` or ``"rho"`` (feasible once that bound
            alone is zero), ``"delta_and_rho"`` (both matter), ``"k_r"`` (infeasible
            even with delta = rho = 0), or ``"k_q"`` (a fixed gain that is not certified).
    """

    def __init__(self, message: str, condition: str, cause: str) -> None:
        super().__init__(message)
        self.condition = condition
        self.cause = cause


class Bounds(NamedTuple):
    """Bounds (12)-(14) of Theorem 1.

    Attributes:
        delta2: delta^2 >= ||dJ^T dJ|| (12), dJ = J_hat - J.
        iota2: iota^2 <= lambda_min(J^T J) (13).
        rho2: rho^2 >= ||J_dot^T J_dot|| (14), 1/s^2 for q_dot in m/s and rad/s.
    """

    delta2: float
    iota2: float
    rho2: float


@dataclass(frozen=True)
class HinfResult:
    """Solution of (20).

    Attributes:
        k_q: Configuration gain k_q = q_k / q (1/s).
        gamma: H-infinity gain of (15) certified by (16)-(19) as printed in the paper.
        q: The scalar q of (16)-(17).
        q_k: The scalar q_k = q k_q.
        P: 9 x 9 matrix P of (16).
        F1, F2, G1, G2: 9 x 9 matrices of (17).
        status: cvxpy status of the solve.
        solver: Solver used.
        delta2, iota2, rho2, k_r: The bounds and velocity gain it was solved for.
        margin: Smallest eigenvalue of the (16) matrix and of minus the (17) matrix,
            recomputed in numpy at the solution (> 0 when both LMIs hold).
    """

    k_q: float
    gamma: float
    q: float
    q_k: float
    P: FloatArray
    F1: FloatArray
    F2: FloatArray
    G1: FloatArray
    G2: FloatArray
    status: str
    solver: str
    delta2: float
    iota2: float
    rho2: float
    k_r: float
    margin: float

    @property
    def verified(self) -> bool:
        """True when the recomputed LMIs (16)-(17) hold strictly (``margin`` > 0).

        A first-order solver (SCS) may report ``optimal`` slightly outside the cone.
        """
        return self.margin > 0.0

    @property
    def gamma_proof(self) -> float:
        """Gain certified by the proof's own quadratic form (q/2 couplings): gamma / 2."""
        return self.gamma / 2.0

    def lmi16(self) -> FloatArray:
        """The 18 x 18 matrix of (16) at the solution."""
        return lmi_matrices(self)[0]

    def lmi17(self) -> FloatArray:
        """The 63 x 63 matrix of (17) at the solution."""
        return lmi_matrices(self)[1]


def _lmi_blocks(
    mats: Sequence[Any], q: Any, q_k: Any, gamma2: Any, eye: Any, zero: Any, bounds: Bounds,
    k_r: float,
) -> tuple[list[list[Any]], list[list[Any]]]:
    """Block rows of (16) and (17)-(19), generic over numbers, arrays and cvxpy.

    Args:
        mats: (P, F1, F2, G1, G2), scalars (with eye = 1) or 9 x 9 blocks (eye = I_9).
        q: The scalar q.
        q_k: The scalar q_k = q k_q.
        gamma2: gamma^2.
        eye: Identity block (1 or I_9).
        zero: Zero block (0 or 0_9).
        bounds: delta^2, iota^2, rho^2.
        k_r: Velocity-loop gain k_R (1/s).
    """
    P, F1, F2, G1, G2 = mats
    a = bounds.delta2 / (2.0 * bounds.iota2)  # delta^2 / (2 iota^2), (26)-(28)
    b = bounds.rho2 / (2.0 * bounds.iota2)  # rho^2 / (2 iota^2)
    qI, kqI = q * eye, k_r * q_k * eye
    xi11 = eye + a * (G1 + G2) - kqI  # Xi_11, with q_k (see module docstring)
    xi12 = 0.5 * P - 0.5 * kqI - 0.5 * k_r * qI
    xi22 = b * (F1 + F2) - k_r * qI + qI
    lmi16 = [[P, qI], [qI, qI]]  # (16)
    # (17): rows/columns e, e', w (Xi, (19)), then F1, G1, F2, G2 (E2 q, E2 k_R q_k,
    # E1 q, E1 k_R q_k with E1, E2 of (18)).
    lmi17 = [
        [xi11, xi12, qI, zero, zero, qI, kqI],
        [xi12, xi22, qI, qI, kqI, zero, zero],
        [qI, qI, -gamma2 * eye, zero, zero, zero, zero],
        [zero, qI, zero, -2.0 * F1, zero, zero, zero],
        [zero, kqI, zero, zero, -2.0 * G1, zero, zero],
        [qI, zero, zero, zero, zero, -2.0 * F2, zero],
        [kqI, zero, zero, zero, zero, zero, -2.0 * G2],
    ]
    return lmi16, lmi17


def lmi_matrices(result: HinfResult) -> tuple[FloatArray, FloatArray]:
    """Assemble the full (16) (18 x 18) and (17) (63 x 63) matrices in numpy."""
    mats = (result.P, result.F1, result.F2, result.G1, result.G2)
    bounds = Bounds(result.delta2, result.iota2, result.rho2)
    b16, b17 = _lmi_blocks(
        mats, result.q, result.q_k, result.gamma**2, np.eye(DIM), np.zeros((DIM, DIM)),
        bounds, result.k_r,
    )
    return np.block(b16), np.block(b17)


def _sym(expr: cp.Expression) -> cp.Expression:
    return 0.5 * (expr + expr.T)


def _solve(
    bounds: Bounds,
    k_r: float,
    structure: Literal["scalar", "full"],
    eps: float,
    solver: str,
    k_q: float | None = None,
    gamma_max: float | None = None,
) -> tuple[str, dict[str, Any]]:
    """Solve (20), or min gamma^2 at a fixed k_q (q_k = k_q q), for (status, values).

    The strict inequalities are imposed with a margin: (16) >= eps I, (17) <= -eps I.
    ``gamma_max`` adds gamma^2 <= gamma_max^2, so the problem is infeasible when no
    solution reaches that gain.
    """
    names = ("P", "F1", "F2", "G1", "G2")
    eye: Any
    zero: Any
    if structure == "scalar":
        mats = [cp.Variable(name=n) for n in names]
        eye, zero = 1.0, 0.0
    else:
        mats = [cp.Variable((DIM, DIM), symmetric=True, name=n) for n in names]
        eye, zero = np.eye(DIM), np.zeros((DIM, DIM))
    q, q_k, gamma2 = cp.Variable(name="q"), cp.Variable(name="q_k"), cp.Variable(name="gamma2")
    b16, b17 = _lmi_blocks(mats, q, q_k, gamma2, eye, zero, bounds, k_r)
    m16, m17 = _sym(cp.bmat(b16)), _sym(cp.bmat(b17))
    constraints = [m16 >> eps * np.eye(m16.shape[0]), m17 << -eps * np.eye(m17.shape[0])]
    if k_q is not None:
        constraints.append(q_k == k_q * q)
    if gamma_max is not None:
        constraints.append(gamma2 <= gamma_max**2)
    problem = cp.Problem(cp.Minimize(gamma2), constraints)
    problem.solve(solver=solver)
    if problem.status not in _SOLVED:
        return str(problem.status), {}
    to_matrix = np.eye(DIM) if structure == "scalar" else 1.0
    values: dict[str, Any] = {
        n: np.asarray(m.value, dtype=float) * to_matrix for n, m in zip(names, mats, strict=True)
    }
    scalars = {"q": q, "q_k": q_k, "gamma2": gamma2}
    values.update({n: float(np.asarray(v.value)) for n, v in scalars.items()})
    return str(problem.status), values


def _check_inputs(delta2: float, iota2: float, rho2: float, k_r: float) -> Bounds:
    for name, value, positive in (
        ("delta2", delta2, False), ("iota2", iota2, True), ("rho2", rho2, False),
        ("k_r", k_r, True),
    ):
        if not np.isfinite(value) or value < 0 or (positive and value == 0):
            need = "> 0" if positive else ">= 0"
            raise ValueError(f"{name} must be finite and {need}, got {value!r}")
    return Bounds(float(delta2), float(iota2), float(rho2))


def _feasible(bounds: Bounds, k_r: float, eps: float, solver: str) -> bool:
    return _solve(bounds, k_r, "scalar", eps, solver)[0] in _SOLVED


def _infeasible_error(
    bounds: Bounds, k_r: float, eps: float, solver: str
) -> InfeasibleBoundsError:
    """Say which bound makes (17) infeasible, by relaxing delta and rho to zero.

    (16) alone always holds (e.g. P = 2 q I, q > 0), so the failing condition is (17).
    """
    a = bounds.delta2 / (2 * bounds.iota2)
    b = bounds.rho2 / (2 * bounds.iota2)
    head = (
        f"LMI (17) of Theorem 1 is infeasible with (16) for delta2={bounds.delta2:g}, "
        f"iota2={bounds.iota2:g}, rho2={bounds.rho2:g}, k_r={k_r:g}"
    )
    if not _feasible(Bounds(0.0, bounds.iota2, 0.0), k_r, eps, solver):
        msg = f"{head}: no k_q works even for an exact, constant Jacobian; raise k_r"
        return InfeasibleBoundsError(msg, "(17)", "k_r")
    without_delta = _feasible(bounds._replace(delta2=0.0), k_r, eps, solver)
    without_rho = _feasible(bounds._replace(rho2=0.0), k_r, eps, solver)
    if without_delta and not without_rho:
        msg = f"{head}: the Jacobian uncertainty delta^2/(2 iota^2) = {a:.4g} is too large"
        return InfeasibleBoundsError(msg, "(17)", "delta")
    if without_rho and not without_delta:
        msg = f"{head}: the Jacobian rate rho^2/(2 iota^2) = {b:.4g} is too large"
        return InfeasibleBoundsError(msg, "(17)", "rho")
    msg = (
        f"{head}: the uncertainty delta^2/(2 iota^2) = {a:.4g} and the Jacobian rate "
        f"rho^2/(2 iota^2) = {b:.4g} are too large together"
    )
    return InfeasibleBoundsError(msg, "(17)", "delta_and_rho")


def _result(
    values: dict[str, Any], status: str, solver: str, bounds: Bounds, k_r: float
) -> HinfResult:
    """Package a solution and recompute the LMIs' margin in numpy."""
    result = HinfResult(
        k_q=values["q_k"] / values["q"], gamma=float(np.sqrt(values["gamma2"])),
        q=values["q"], q_k=values["q_k"], P=values["P"], F1=values["F1"], F2=values["F2"],
        G1=values["G1"], G2=values["G2"], status=status, solver=solver,
        delta2=bounds.delta2, iota2=bounds.iota2, rho2=bounds.rho2, k_r=k_r,
        margin=float("nan"),
    )
    m16, m17 = lmi_matrices(result)
    margin = min(np.linalg.eigvalsh(m16)[0], -np.linalg.eigvalsh(m17)[-1])
    return replace(result, margin=float(margin))


def tune_hinf_gain(
    delta2: float,
    iota2: float,
    rho2: float,
    k_r: float,
    *,
    structure: Literal["scalar", "full"] = "scalar",
    eps: float = 1e-6,
    solver: str = "CLARABEL",
) -> HinfResult:
    """Solve (20): the k_q of (5) with the smallest H-infinity gain gamma of (15).

    With delta = 0 (exact Jacobian) the infimum is approached as k_q -> infinity and
    gamma -> 0, so the returned pair is where the solver stops.

    Args:
        delta2: delta^2 of (12), bound on ||dJ^T dJ||.
        iota2: iota^2 of (13), bound below lambda_min(J^T J).
        rho2: rho^2 of (14), bound on ||J_dot^T J_dot|| (1/s^2).
        k_r: Velocity-loop gain k_R of (6) (1/s).
        structure: ``"scalar"`` (P, F, G multiples of I_9, 7 x 7 LMI, exact, see the
            module docstring) or ``"full"`` (9 x 9 symmetric matrices, 63 x 63 LMI).
        eps: Margin of the strict inequalities.
        solver: A cvxpy SDP solver (``CLARABEL`` or ``SCS``).

    Returns:
        The gain, gamma and the LMI variables, with the numerically checked margin.

    Raises:
        ValueError: for non-finite or negative inputs (naming the argument).
        InfeasibleBoundsError: if (16)-(17) have no solution, naming the failing bound.
    """
    bounds = _check_inputs(delta2, iota2, rho2, k_r)
    status, values = _solve(bounds, float(k_r), structure, eps, solver)
    if not values:
        raise _infeasible_error(bounds, float(k_r), eps, solver)
    return _result(values, status, solver, bounds, float(k_r))


def certify_gain(
    k_q: float,
    delta2: float,
    iota2: float,
    rho2: float,
    k_r: float,
    *,
    eps: float = 1e-6,
    solver: str = "CLARABEL",
) -> HinfResult:
    """The smallest gamma Theorem 1 certifies for a given gain k_q (1/s).

    Raises:
        ValueError: for a non-positive k_q or bad bounds (naming the argument).
        InfeasibleBoundsError: with cause ``"k_q"`` if the LMIs hold for other gains
            but not this one, else as :func:`tune_hinf_gain`.
    """
    if not np.isfinite(k_q) or k_q <= 0:
        raise ValueError(f"k_q must be finite and > 0, got {k_q!r}")
    bounds = _check_inputs(delta2, iota2, rho2, k_r)
    status, values = _solve(bounds, float(k_r), "scalar", eps, solver, k_q=float(k_q))
    if values:
        return _result(values, status, solver, bounds, float(k_r))
    if _feasible(bounds, float(k_r), eps, solver):
        msg = (
            f"LMI (17) of Theorem 1 is infeasible with (16) at k_q={k_q:g} for "
            f"delta2={delta2:g}, iota2={iota2:g}, rho2={rho2:g}, k_r={k_r:g}; other gains "
            "are certified (see tune_hinf_gain)"
        )
        raise InfeasibleBoundsError(msg, "(17)", "k_q")
    raise _infeasible_error(bounds, float(k_r), eps, solver)


def gamma_is_certified(
    gamma: float,
    delta2: float,
    iota2: float,
    rho2: float,
    k_r: float,
    *,
    eps: float = 1e-6,
    solver: str = "CLARABEL",
) -> bool:
    """Whether (16)-(17) (LMI (19) as printed) hold with gain ``gamma`` for some k_q.

    A feasibility problem of its own: the LMIs with gamma^2 <= ``gamma``^2 and k_q free
    (q and q_k both variables), solved and then checked in numpy; it does not read the
    optimum of :func:`tune_hinf_gain`.

    Raises:
        ValueError: for a non-positive ``gamma`` or bad bounds (naming the argument).
    """
    if not np.isfinite(gamma) or gamma <= 0:
        raise ValueError(f"gamma must be finite and > 0, got {gamma!r}")
    bounds = _check_inputs(delta2, iota2, rho2, k_r)
    status, values = _solve(bounds, float(k_r), "scalar", eps, solver, gamma_max=float(gamma))
    if not values:
        return False
    result = _result(values, status, solver, bounds, float(k_r))
    return result.verified and result.gamma <= gamma * (1.0 + 1e-6)
