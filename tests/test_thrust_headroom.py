"""limit_feedback: the feedback gives way to the thrust cap, always keeping its headroom."""

import numpy as np
import pytest

from multilift.configs.schema import load_system_config
from multilift.controllers.acts_backstepping_gamma import ACTSBacksteppingGamma
from multilift.controllers.thrust_headroom import limit_feedback


def test_the_largest_feedback_share_within_each_bound() -> None:
    rng = np.random.default_rng(0)
    cap = np.full(3, 16.0)
    for _ in range(200):
        f0 = rng.normal(0.0, 4.0, (3, 3)) + [0.0, 0.0, 11.0]
        f0 *= np.minimum(1.0, 17.9 / np.linalg.norm(f0, axis=1))[:, None]  # feasible
        f1 = f0 + rng.normal(0.0, 6.0, (3, 3))
        out = limit_feedback(f0, f1, cap, np.full(3, 18.0), 1.0)
        bound = np.minimum(18.0, np.maximum(cap, np.linalg.norm(f0, axis=1) + 1.0))
        norms = np.linalg.norm(out, axis=1)
        assert (norms <= bound + 1e-9).all()
        k = np.linalg.lstsq((f1 - f0).reshape(-1, 1), (out - f0).ravel(), rcond=None)[0][0]
        assert np.allclose(out, f0 + k * (f1 - f0)) and -1e-12 <= k <= 1.0 + 1e-12
        if (np.linalg.norm(f1, axis=1) <= bound).all():
            assert out is f1 or np.array_equal(out, f1)  # within the bounds: untouched
        else:
            assert np.isclose(norms - bound, 0.0, atol=1e-9).any()  # the largest share


def test_a_reserve_at_or_above_the_maximum_thrust_is_refused() -> None:
    with pytest.raises(ValueError, match="thrust_reserve_n"):
        ACTSBacksteppingGamma.from_config(load_system_config("acts"),
                                          {"shaper": {"thrust_reserve_n": 18.0}})
    with pytest.raises(ValueError, match="thrust_reserve_n"):
        ACTSBacksteppingGamma.from_config(load_system_config("acts"),
                                          {"shaper": {"thrust_reserve_n": -1.0}})
