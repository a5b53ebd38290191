"""A process that builds and closes batches in a loop stays near one batch's memory."""

import os
import sys

import gymnasium as gym
import numpy as np
import pytest

import multilift  # noqa: F401
from multilift.envs.core.heap import release_free_heap

pytestmark = pytest.mark.integration


def _resident_mb() -> float:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


@pytest.mark.skipif(not sys.platform.startswith("linux") or not release_free_heap(),
                    reason="measures glibc's heap through /proc")
def test_building_and_closing_batches_does_not_grow_the_process():
    def build_and_close() -> None:
        env = gym.make_vec("multilift/ACTS-v1", num_envs=16,
                           vectorization_mode="vector_entry_point", scenario="acts/hover")
        env.reset(seed=0)
        env.step(np.zeros(env.action_space.shape, np.float32))
        env.close()

    for _ in range(2):
        build_and_close()
    start = _resident_mb()
    for _ in range(6):
        build_and_close()
    # Without the collect-and-trim at close an ACTS batch of 16 left about 9 MB per build.
    assert _resident_mb() - start < 12.0
