"""The ACTS backstepping baseline flown in MuJoCo: the paper's simulation study."""

import pytest

from multilift.evaluation.episodes import run_episode

pytestmark = pytest.mark.integration

STUDY = ("acts/trig-200hz", "acts/trig-50hz", "acts/trig-50hz-noise", "acts/trig-30hz-noise")


@pytest.fixture(scope="module")
def study():
    return {
        name: run_episode("acts", "backstepping", name, seed=0,
                          env_kwargs={"compute_capacity_margin": False}).metrics
        for name in STUDY
    }


def test_200hz_tracks_under_one_centimetre(study):
    m = study["acts/trig-200hz"]
    assert not m["crashed"]
    assert m["rms_position_error_m"] < 0.01
    assert m["rms_angle_error_deg"] < 1.0


def test_errors_grow_with_lower_rate_and_noise(study):
    rms = [study[name]["rms_position_error_m"] for name in STUDY]
    angles = [study[name]["rms_angle_error_deg"] for name in STUDY]
    # The paper's plots: 200 Hz < 50 Hz < 50 Hz with noise < 30 Hz with noise.
    assert rms == sorted(rms), rms
    assert angles == sorted(angles), angles
    assert rms[-1] < 0.02  # still tracking at 30 Hz with mocap noise and latency


def test_hover_holds_tensions_and_stays_aloft():
    m = run_episode("acts", "backstepping", "acts/hover", seed=3).metrics
    assert m["success"] and not m["crashed"]
    assert m["slack_events"] == 0 and m["min_tension_n"] > 1.0
    assert m["min_capacity_margin"] > 1.0  # 0.65 kg at theta = 40 deg: far inside the set
