"""H-infinity tuning of k_q by the LMIs (16)-(20) and the bounds (21) of Theorem 1."""

from __future__ import annotations

import json

import numpy as np
import pytest

from multilift.configs.schema import load_system_config
from multilift.controllers.hinf_bounds import trajectory_bounds, uncertainty_bounds
from multilift.controllers.hinf_tuning import (
    InfeasibleBoundsError,
    certify_gain,
    gamma_is_certified,
    lmi_matrices,
    tune_hinf_gain,
)
from multilift.envs.core.trajectories import quintic_blend
from multilift.envs.models.flycrane import FlyCraneModel
from multilift.evaluation.text_reports import format_tune_report
from multilift.evaluation.tune_report import tune_report

pytestmark = pytest.mark.unit

PAPER = (0.055, 0.078, 0.01, 15.0)  # delta^2, iota^2, rho^2, k_R of the paper's Sec. IV
MODEL = FlyCraneModel.from_config(load_system_config("flycrane"))
#: The paper's final configuration q_d(T) of Sec. IV (m, rad).
PAPER_GOAL = np.r_[0.28, -0.06, 0.7, np.deg2rad([8, 13, 53, 32, 20, 62])]


def quintic(q0: np.ndarray, q1: np.ndarray, duration: float, n: int = 41):
    """Rest-to-rest quintic samples (q, q_dot) from q0 to q1."""
    blends = np.array([quintic_blend(s) for s in np.linspace(0, 1, n)])
    return q0 + np.outer(blends[:, 0], q1 - q0), np.outer(blends[:, 1], q1 - q0) / duration


@pytest.fixture(scope="module")
def paper_result():
    return tune_hinf_gain(*PAPER)


def test_paper_bounds_are_feasible_and_reproduce_the_paper_gain(paper_result) -> None:
    assert paper_result.status == "optimal"
    assert paper_result.k_q == pytest.approx(0.38, abs=0.005)  # the paper's k_q = 0.38
    assert paper_result.gamma > 1.0  # the paper's gamma = 1 is not certified by (16)-(17)
    assert paper_result.gamma == pytest.approx(4.75, abs=0.01)
    assert paper_result.q > 0 and paper_result.q_k > 0


@pytest.mark.parametrize(("k_r", "k_q"), [(15.0, 0.38), (15.0, 2.0), (2.0, 1.0), (4.0, 3.0)])
def test_proof_gain_bounds_the_nominal_loops_hinf_norm(k_r, k_q) -> None:
    # With an exact, constant Jacobian (delta = rho = 0) the error dynamics (10) are
    # e'' = -k_R k_q e - k_R e' + w on each axis, H(s) = 1 / (s^2 + k_R s + k_R k_q).
    # The proof's gain (gamma / 2) must bound ||H||_inf; when the loop is overdamped
    # enough that |H| peaks at s = 0 (k_R >= 2 k_q), the LMIs are lossless and it equals
    # ||H||_inf = 1 / (k_R k_q), so the printed gamma is twice the true gain.
    res = certify_gain(k_q, 0.0, 0.078, 0.0, k_r)
    omega = np.r_[0.0, np.logspace(-3, 3, 60001)]
    hinf = float(np.max(1.0 / np.abs(-(omega**2) + 1j * omega * k_r + k_r * k_q)))
    assert res.gamma_proof >= hinf * (1 - 1e-6)
    if k_r >= 2 * k_q:
        assert hinf == pytest.approx(1.0 / (k_r * k_q), rel=1e-6)
        # (the eps = 1e-6 margin of the strict LMIs costs up to 0.3 %: 0.03341 vs 1/30)
        assert res.gamma_proof == pytest.approx(hinf, rel=5e-3)
        assert res.gamma > 1.9 * hinf


def test_lmis_hold_numerically_at_the_solution(paper_result) -> None:
    m16, m17 = lmi_matrices(paper_result)
    assert m16.shape == (18, 18) and m17.shape == (63, 63)
    assert np.linalg.eigvalsh(m16)[0] > 0  # (16) positive definite
    assert np.linalg.eigvalsh(m17)[-1] < 0  # (17) negative definite
    assert paper_result.margin > 0 and paper_result.verified
    # gamma is minimal, so (17) is active at the optimum: its largest eigenvalue sits at
    # the imposed margin -eps (1e-6), not deeper inside the cone.
    assert np.linalg.eigvalsh(m17)[-1] == pytest.approx(-1e-6, rel=0.05)
    # Slightly below the optimum no solution exists (an independent feasibility solve).
    assert gamma_is_certified(paper_result.gamma * 1.001, *PAPER)
    assert not gamma_is_certified(paper_result.gamma * 0.999, *PAPER)


def test_scalar_blocks_are_a_kronecker_product(paper_result) -> None:
    # Each 9x9 block is c I_9: the 63 eigenvalues are the 7 of the reduced LMI, 9 times.
    m17 = paper_result.lmi17()
    reduced = m17[::9, ::9]
    eig = np.sort(np.repeat(np.linalg.eigvalsh(reduced), 9))
    np.testing.assert_allclose(np.linalg.eigvalsh(m17), eig, atol=1e-9)


@pytest.mark.filterwarnings("ignore:Solution may be inaccurate")
def test_full_matrices_give_the_scalar_optimum(paper_result) -> None:
    full = tune_hinf_gain(*PAPER, structure="full")
    assert full.gamma == pytest.approx(paper_result.gamma, rel=1e-4)
    assert full.k_q == pytest.approx(paper_result.k_q, rel=1e-3)
    assert full.verified and np.linalg.eigvalsh(full.lmi17())[-1] < 0


def test_gamma_is_minimal_over_fixed_gains(paper_result) -> None:
    for k_q in (0.2, 0.38, 0.5):
        fixed = certify_gain(k_q, *PAPER)
        assert fixed.k_q == pytest.approx(k_q)
        assert fixed.gamma >= paper_result.gamma - 1e-4
        assert np.linalg.eigvalsh(fixed.lmi17())[-1] < 0
    with pytest.raises(InfeasibleBoundsError) as info:
        certify_gain(0.9, *PAPER)
    assert info.value.cause == "k_q"


@pytest.mark.parametrize(
    ("bounds", "cause"),
    [
        ((5.0, 0.078, 0.01, 15.0), "delta"),
        ((0.01, 0.078, 30.0, 15.0), "rho"),
        ((0.055, 0.078, 0.01, 2.0), "delta_and_rho"),
        ((0.055, 0.078, 0.01, 0.5), "k_r"),
    ],
)
def test_infeasible_bounds_name_the_failing_condition(bounds, cause) -> None:
    with pytest.raises(InfeasibleBoundsError, match=r"LMI \(17\)") as info:
        tune_hinf_gain(*bounds)
    assert info.value.condition == "(17)" and info.value.cause == cause
    assert isinstance(info.value, ValueError)


def test_bad_inputs_are_value_errors_naming_the_argument() -> None:
    with pytest.raises(ValueError, match="iota2"):
        tune_hinf_gain(0.055, 0.0, 0.01, 15.0)
    with pytest.raises(ValueError, match="delta2"):
        tune_hinf_gain(float("nan"), 0.078, 0.01, 15.0)
    with pytest.raises(ValueError, match="k_r"):
        tune_hinf_gain(0.055, 0.078, 0.01, -1.0)


def test_trajectory_bounds_follow_eq_21() -> None:
    q_traj, q_dot_traj = quintic(MODEL.q_home, PAPER_GOAL, 40.0)
    exact = trajectory_bounds(MODEL, MODEL, q_traj, q_dot_traj)
    assert exact.delta2 == 0.0
    sv = [np.linalg.svd(MODEL.jacobian(q), compute_uv=False)[-1] for q in q_traj]
    assert exact.iota2 == pytest.approx(min(sv) ** 2)
    assert exact.rho2 > 0
    at_rest = trajectory_bounds(MODEL, MODEL, q_traj[:1], np.zeros((1, 9)))
    assert at_rest.rho2 == 0.0
    longer = MODEL.with_cable_length_scale(1.1)
    d_jac = MODEL.jacobian(q_traj[0]) - longer.jacobian(q_traj[0])
    single = trajectory_bounds(longer, MODEL, q_traj[:1], q_dot_traj[:1])
    assert single.delta2 == pytest.approx(np.linalg.norm(d_jac.T @ d_jac, 2))
    with pytest.raises(ValueError, match=r"\(T, 9\)"):
        trajectory_bounds(MODEL, MODEL, q_traj, q_dot_traj[:-1])


def test_uncertainty_bounds_cover_the_papers_cable_error_and_certify_its_gain() -> None:
    q_traj, q_dot_traj = quintic(MODEL.q_home, PAPER_GOAL, 40.0)
    cables = uncertainty_bounds(MODEL, q_traj, q_dot_traj, 0.10, samples=0)
    plus10 = trajectory_bounds(MODEL.with_cable_length_scale(1.1), MODEL, q_traj, q_dot_traj)
    assert cables.delta2 >= plus10.delta2 and cables.iota2 <= plus10.iota2
    assert cables.delta2 == pytest.approx(0.052, abs=0.002)  # the paper's delta^2 = 0.055
    # The shipped k_q = 0.38 is certified for these bounds: (16)-(17) hold at its gamma
    # (8.34), which is no lower than the optimum over k_q (7.59 at k_q = 0.29).
    shipped = certify_gain(0.38, *cables, 15.0)
    assert shipped.verified and np.linalg.eigvalsh(shipped.lmi17())[-1] < 0
    assert shipped.k_q == pytest.approx(0.38)
    assert shipped.gamma >= tune_hinf_gain(*cables, 15.0).gamma - 1e-4
    sampled = uncertainty_bounds(MODEL, q_traj, q_dot_traj, 0.10, samples=8, seed=1)
    assert sampled.delta2 >= cables.delta2 and sampled.iota2 <= cables.iota2
    assert sampled == uncertainty_bounds(MODEL, q_traj, q_dot_traj, 0.10, samples=8, seed=1)
    assert uncertainty_bounds(MODEL, q_traj, q_dot_traj, 0.0, samples=2).delta2 == 0.0
    with pytest.raises(ValueError, match="rel_uncertainty"):
        uncertainty_bounds(MODEL, q_traj, q_dot_traj, 1.5)


def test_tune_report_computes_its_verdicts() -> None:
    report = tune_report()
    for key in ("k_q", "gamma", "delta2", "iota2", "rho2", "k_r", "status",
                "k_q_matches_paper", "gamma_1_certified", "paper_gamma_reproduced"):
        assert key in report
    assert report["k_q"] == pytest.approx(0.38, abs=0.005)
    # The paper's bounds: k_q = 0.3788 is within 0.005 of the paper's 0.38; the minimum
    # gamma is 4.75, and the feasibility solve at gamma = 1 fails on its own.
    assert report["inputs_are_paper_bounds"] is True
    assert report["k_q_matches_paper"] is True
    assert report["gamma_1_certified"] is False
    assert report["paper_gamma_reproduced"] is False
    assert report == json.loads(json.dumps(report))
    text = format_tune_report(report)
    assert "paper reports k_q = 0.38" in text and "matches" in text
    assert "no k_q reaches gamma = 1" in text and "not reproduced" in text
    # A smaller delta^2: k_q = 1.52, gamma = 0.48 - both verdicts flip.
    other = tune_report(0.03, 0.078, 0.01, 15.0)
    assert other["inputs_are_paper_bounds"] is False
    assert other["k_q_matches_paper"] is False and other["gamma_1_certified"] is True
    assert other["paper_gamma_reproduced"] is False  # gamma = 0.48, not 1
    text = format_tune_report(other)
    assert "differs" in text and "some k_q reaches gamma = 1" in text
    # delta^2 = 0.0391 puts the optimum just under 1 (0.996): the paper's gamma is met.
    near = tune_report(0.0391, 0.078, 0.01, 15.0)
    assert near["gamma"] == pytest.approx(1.0, abs=0.01) and near["gamma"] < 1.0
    assert near["gamma_1_certified"] is True and near["paper_gamma_reproduced"] is True
    # Just above it (gamma = 1.004) no gain reaches 1.
    assert tune_report(0.0392, 0.078, 0.01, 15.0)["gamma_1_certified"] is False
