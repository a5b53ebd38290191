"""The papers' published numbers, in one place, for the reports that compare with them."""

from __future__ import annotations

#: ACTS paper, "Wrench Analysis - Results": load (kg), max gamma (N), theta(gamma=0) and
#: theta_crash (deg).
ACTS_WRENCH_TABLE: tuple[tuple[float, float, float, float], ...] = (
    (1.15, 3.7, 71.0, 70.0),
    (1.35, 2.8, 67.0, 65.0),
    (1.65, 1.6, 58.0, 60.0),
    (1.85, 1.0, 51.0, 55.0),
    (2.05, 0.5, 40.0, 50.0),
    (2.15, 0.25, 34.0, 35.0),
)
ACTS_THETA_MIN_DEG = 35.0  # paper: "theta_min = 35 deg due to collisions"

#: The paper's bounds and velocity gain (Sec. IV) and what it reports for them.
FLYCRANE_PAPER_BOUNDS = {"delta2": 0.055, "iota2": 0.078, "rho2": 0.01, "k_r": 15.0}
FLYCRANE_PAPER_RESULT = {"k_q": 0.38, "gamma": 1.0}
