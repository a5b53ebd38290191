"""The papers' limit experiments in flight (slow: about 40 s; run with -m slow)."""

import pytest

from multilift.evaluation.experiments import dynamic_limit, wrench_limit

pytestmark = pytest.mark.slow


def test_gamma_zero_predicts_loss_of_control_in_flight():
    """ACTS paper: "gamma = 0 accurately predicts loss of controllability"."""
    rows = wrench_limit()
    assert len(rows) == 6
    for row in rows:
        assert row["theta_crash_deg"] is not None, row
        # Control is lost just after gamma crosses zero, never before it.
        assert 0.0 <= row["theta_crash_deg"] - row["theta_gamma_zero_deg"] < 3.0, row


def test_dynamic_limit_is_the_wrench_limit():
    rows = dynamic_limit()
    for row in rows:
        assert row["fail_acceleration_m_s2"] is not None, row
        assert row["min_gamma_ok_run_n"] > 0.0, row  # the last run that held stayed inside
        assert row["min_gamma_before_failure_n"] < 0.0, row  # failure only outside the set
