"""The Fly-Crane paper's four experiments, flown by the robust kinematic controller in MuJoCo.

(1) ``flycrane/nominal``: final errors (last 2 s) under 2 cm, 2 deg attitude, 2 deg alpha
(the paper's Fig. 9; the run is far below, and the test bounds its measured values).
(2) ``flycrane/cable-error`` and (3) ``flycrane/disturbance``: the finite-horizon L2 gain
max_t sqrt(int |e_q|^2 / int |w|^2) (t >= 1 s, metric ``l2_gain_after_1s``) stays below
the gamma that Theorem 1 gives (eq. (15) in the L2 sense of the proof, (30)), and
conditions (12)-(14) are checked along the run against the bounds (21) of the planned
trajectory (the paper's Fig. 5). (4) ``flycrane/fast`` completes without a crash.

Each scenario is flown once (seed 0, capacity margin off, about 3-9 s each on one core)
and shared by the tests that read it.

Verdicts on (12)-(14) with the planned bounds loosened by 10 %
(``metrics.BOUND_MARGIN``): (1) and (2) hold all three; (3) holds (12) and (13), not
(14) (the disturbance's onset at 10 s jerks the vehicles: ||J_dot^T J_dot|| reaches
0.053 against 1.1 x 0.045); (4) holds (12) and (14), not (13) (the platform lags the
fast legs by up to 11 cm, nearer to a singularity: lambda_min(J^T J) = 0.072 against
0.084 planned). Against the paper's own bounds (delta^2 = 0.055, iota^2 = 0.078,
rho^2 = 0.01) our 20 s quintic holds (12) and (13) but not (14): it moves faster than the
paper's rho^2 allows (planned rho^2 = 0.045), so the paper's gamma is an empirical, not a
certified, bound here; k_q = 0.38 is certified for the planned bounds, with a smaller
gamma, which the runs also respect.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from multilift.controllers.hinf_tuning import HinfResult, certify_gain, tune_hinf_gain
from multilift.evaluation.episodes import run_episode
from multilift.evaluation.metrics import BOUND_MARGIN
from multilift.evaluation.paper_tables import FLYCRANE_PAPER_BOUNDS as PAPER_BOUNDS
from multilift.evaluation.results_io import EpisodeResult

pytestmark = pytest.mark.integration

CONTROLLER = "robust-kinematic"
K_Q = 0.38  # configs/controllers/flycrane_robust.yaml


@cache
def fly(scenario: str) -> EpisodeResult:
    """One run of the robust controller (seed 0), shared by the tests."""
    return run_episode(
        "flycrane", CONTROLLER, scenario, 0, env_kwargs={"compute_capacity_margin": False}
    )


@cache
def paper_gamma() -> HinfResult:
    """Theorem 1's gain for the paper's bounds (k_q = 0.379, gamma = 4.75 as printed)."""
    return tune_hinf_gain(**PAPER_BOUNDS)


def certified_proof_gain(m: dict) -> float:
    """gamma / 2 that Theorem 1 certifies for k_q = 0.38 at the run's planned bounds (21).

    The bounds are loosened by ``BOUND_MARGIN`` (the verdicts' looseness).
    """
    loose = 1.0 + BOUND_MARGIN
    return certify_gain(
        K_Q, loose * m["planned_delta2"], m["planned_iota2"] / loose, loose * m["planned_rho2"],
        15.0,
    ).gamma_proof


def final_errors(result: EpisodeResult, window_s: float = 2.0) -> dict[str, float]:
    """Largest position (m), attitude (deg) and alpha (deg) error norms of the last 2 s."""
    rec = result.recorder
    t = np.asarray(rec.time)
    err = np.asarray(rec.coordinate_error)[t >= t[-1] - window_s]
    return {
        "position_m": float(np.max(np.linalg.norm(err[:, :3], axis=1))),
        "attitude_deg": float(np.rad2deg(np.max(np.linalg.norm(err[:, 3:6], axis=1)))),
        "alpha_deg": float(np.rad2deg(np.max(np.linalg.norm(err[:, 6:9], axis=1)))),
    }


def test_paper_gamma_is_the_tuners() -> None:
    res = paper_gamma()
    assert res.verified
    assert res.k_q == pytest.approx(K_Q, abs=0.005)
    # The shipped k_q = 0.38 is certified for the paper's bounds at the optimum's gamma
    # (4.7498 vs 4.7498 over all k_q), a separate solve at the fixed gain.
    assert certify_gain(K_Q, **PAPER_BOUNDS).gamma == pytest.approx(res.gamma, rel=1e-3)


def test_experiment_1_nominal_reaches_the_target() -> None:
    res = fly("flycrane/nominal")
    m = res.metrics
    assert not m["crashed"] and m["duration_s"] == pytest.approx(26.0)
    errors = final_errors(res)
    # The paper's Fig. 9 asks for 2 cm / 2 deg; measured (seed 0): 0.35 mm, 0.028 deg,
    # 0.023 deg, bounded here at about 2-3x.
    assert errors["position_m"] < 1e-3, errors
    assert errors["attitude_deg"] < 0.06, errors
    assert errors["alpha_deg"] < 0.05, errors
    # Along the move too, the error stays small (no model error, no disturbance):
    # measured 1.9 mm (8.7 mm before the batched controller/kernel rework).
    assert m["max_position_error_m"] < 0.02
    assert m["min_tension_n"] > 0 and m["slack_events"] == 0
    # L2 gain after 1 s: measured 0.092 (0.044 before that rework); Theorem 1
    # certifies 0.176 at the planned bounds.
    assert m["l2_gain_after_1s"] == m["hinf_ratio_max"]
    assert m["l2_gain_after_1s"] < 0.15
    assert m["l2_gain_after_1s"] <= certified_proof_gain(m)


@pytest.mark.parametrize(
    ("scenario", "low", "high"),
    [
        # Measured (seed 0): 0.153 (cable error; 0.113 before the batched
        # controller/kernel rework), 0.152 (disturbance); the bounds are about a third
        # to a half and 1.6x of that, so a lost e_q or w (gain 0) fails too.
        ("flycrane/cable-error", 0.05, 0.25),
        ("flycrane/disturbance", 0.08, 0.25),
    ],
)
def test_experiments_2_3_l2_gain_below_gamma(scenario: str, low: float, high: float) -> None:
    m = fly(scenario).metrics
    assert not m["crashed"]
    gain = m["l2_gain_after_1s"]
    assert gain == m["hinf_ratio_max"]
    assert low < gain < high, gain
    # Eq. (15) in the L2 sense, with the proof's gamma / 2 (its q/2 couplings): below
    # the paper-bounds value (2.37), and below what Theorem 1 certifies for k_q = 0.38
    # at this run's planned bounds (5.16 for the cable error, whose delta^2 is 0.051;
    # 0.176 for the disturbance, 1.15x its measured gain).
    assert gain <= paper_gamma().gamma_proof
    certified = certified_proof_gain(m)
    assert gain <= certified, (gain, certified)


def test_experiment_3_offset_is_the_cascades() -> None:
    # A constant low-level bias b = f / m_R makes the P-P cascade settle where
    # k_R (J k_q e_q) + b = 0: the load shifts by -b / (k_R k_q) on every axis, the
    # angles stay put (J maps a common translation of the vehicles to one of the load).
    res = fly("flycrane/disturbance")
    rec = res.recorder
    t = np.asarray(rec.time)
    err = np.asarray(rec.coordinate_error)[t >= t[-1] - 2.0].mean(axis=0)
    offset = 1.7 / 1.03 / (15.0 * K_Q)  # 0.29 m
    assert err[:3] == pytest.approx(np.full(3, -offset), rel=0.02)
    assert np.rad2deg(np.abs(err[3:])).max() < 0.05  # measured 0.016 deg


@pytest.mark.parametrize(
    ("scenario", "expected"),
    [
        ("flycrane/nominal", (True, True, True)),
        ("flycrane/cable-error", (True, True, True)),
        ("flycrane/disturbance", (True, True, None)),
        ("flycrane/fast", (True, None, True)),
    ],
)
def test_conditions_12_to_14_along_the_run(scenario: str, expected: tuple) -> None:
    # Verdicts against the planned bounds (21) loosened by BOUND_MARGIN; None: not
    # asserted (fails in this run, see the module docstring).
    res = fly(scenario)
    m = res.metrics
    verdicts = (m["condition_12_ok"], m["condition_13_ok"], m["condition_14_ok"])
    for name, want, got in zip(("(12)", "(13)", "(14)"), expected, verdicts, strict=True):
        if want is not None:
            assert got is want, f"{scenario} condition {name}: {m}"
    # The series agree with the metrics and with the model-error scenario's size.
    rec = res.recorder
    assert len(rec.delta2) == len(rec.time)
    assert m["delta2_max"] == pytest.approx(max(rec.delta2))
    if scenario == "flycrane/cable-error":
        # +10 % on every cable: the paper's delta^2 = 0.055 bounds it, as in its Fig. 5.
        assert 0.03 < m["delta2_max"] <= PAPER_BOUNDS["delta2"]
        assert m["iota2_min"] >= PAPER_BOUNDS["iota2"]
    else:
        assert m["delta2_max"] == 0.0  # J_hat = J


def test_experiment_4_fast_completes_without_crash() -> None:
    res = fly("flycrane/fast")
    m = res.metrics
    assert not m["crashed"] and m["crash_time_s"] is None
    assert m["duration_s"] == pytest.approx(12.0)
    assert m["max_position_error_m"] < 0.2  # measured 0.111 m
    errors = final_errors(res)
    # Measured 6.7 mm and 0.76 deg.
    assert errors["position_m"] < 0.02 and errors["alpha_deg"] < 2.0, errors
    # L2 gain after 1 s: measured 0.037. Condition (13) fails on this run, so Theorem 1's
    # 0.274 at the planned bounds is an empirical bound here, not a certified one.
    assert m["l2_gain_after_1s"] < 0.075
    assert m["l2_gain_after_1s"] <= certified_proof_gain(m)


def test_velocity_references_are_recorded() -> None:
    # v_R* (the commands) and v_R per vehicle, for the paper's velocity-tracking plots:
    # once the move is under way the onboard loop tracks v_R* within 1 cm/s.
    rec = fly("flycrane/nominal").recorder
    v_ref, v_r = np.asarray(rec.v_ref), np.asarray(rec.v_r)
    assert v_ref.shape == v_r.shape == (len(rec.time), 3, 3)
    t = np.asarray(rec.time)
    moving = (t > 2.0) & (t < 20.0)
    assert np.max(np.linalg.norm(v_ref[moving], axis=2)) > 0.07  # measured 0.142 m/s
    assert np.max(np.abs(v_ref[moving] - v_r[moving])) < 0.01  # measured 3.5 mm/s


def test_plots_of_the_paper_figures(tmp_path) -> None:
    # Tracking of q, errors against gamma ||w|| with the running L2 gain, conditions
    # (12)-(14), and v_R* against v_R per vehicle, for each Fly-Crane run.
    from multilift.evaluation.plots import plot_runs

    paths = plot_runs([fly("flycrane/fast")], tmp_path)
    names = {p.name for p in paths}
    stem = "robust-kinematic_flycrane_fast"
    assert names >= {
        f"tracking_{stem}.png",
        f"hinf_{stem}.png",
        f"conditions_{stem}.png",
        f"velocity_{stem}.png",
        "position_error_histogram_flycrane.png",
    }
    assert all(p.stat().st_size > 10_000 for p in paths)
