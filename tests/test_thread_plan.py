"""The training thread plan: numba's and torch's threads never oversubscribe the cores."""

from __future__ import annotations

import pytest

from multilift.training import threads

pytestmark = pytest.mark.unit


@pytest.mark.parametrize(("cores", "n_envs", "numba"), [
    (2, 1, 1), (2, 16, 1), (2, 511, 1), (2, 512, 2), (2, 1024, 2),
    (8, 16, 2), (8, 64, 7), (8, 2048, 8), (1, 4096, 1)])
def test_numba_gets_the_spare_cores_and_every_core_for_large_batches(
        monkeypatch, cores: int, n_envs: int, numba: int) -> None:
    monkeypatch.delenv("MULTILIFT_THREADS", raising=False)
    monkeypatch.setattr(threads, "usable_cores", lambda: cores)
    plan = threads.plan_threads(n_envs)
    assert (plan.numba_threads, plan.torch_threads, plan.source) == (numba, 1, "automatic")


def test_the_override_is_checked(monkeypatch) -> None:
    monkeypatch.setenv("MULTILIFT_THREADS", "3,2")
    assert threads.plan_threads(16).numba_threads == 3
    monkeypatch.setenv("MULTILIFT_THREADS", "two")
    with pytest.raises(ValueError, match="must be 'numba,torch'"):
        threads.plan_threads(16)
