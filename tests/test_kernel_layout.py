"""The step kernel's descriptor: its tables, slot constants and bound arrays agree.

The kernel's arrays and constants are listed once (``kernel_layout.ARRAY_TABLE`` and
``INTS``); these tests fail if a slot is added in one place only: a table entry without
its ``D_*`` constant, a constant without its entry, an array the kernel does not own, a
constant it does not set, or a simulation array it does not share.
"""

import re

import numpy as np
import pytest

from multilift.envs.core import kernel_layout as kl
from multilift.envs.core.step_kernel import StepKernel, step_drivers
from multilift.envs.systems.acts import ACTSEnv
from multilift.envs.systems.fpr import FprEnv

pytestmark = pytest.mark.unit


def test_every_slot_has_one_constant_and_every_constant_a_slot():
    names = kl.ARRAYS + kl.INTS
    assert len(set(names)) == len(names), "a name appears twice in the tables"
    constants = {key: value for key, value in vars(kl).items() if re.fullmatch(r"D_[A-Z0-9_]+",
                                                                               key)}
    expected = {f"D_{name.upper()}": slot for slot, name in enumerate(names)}
    assert constants == expected
    assert [name for name, _, _ in kl.ARRAY_TABLE] == list(kl.ARRAYS)
    assert set(kl.ROW_ARRAYS) <= set(kl.ARRAYS) and set(kl.DTYPES) == set(kl.ARRAYS)


def test_descriptor_refuses_constants_outside_the_table():
    env = ACTSEnv()
    kern = env._kernel
    ints = {name: int(kern.desc[kl.SLOTS[name]]) for name in kl.INTS}
    with pytest.raises(ValueError, match="extra"):
        kl.descriptor(kern._arrays, {**ints, "extra": 1})
    with pytest.raises(ValueError, match="num"):
        kl.descriptor(kern._arrays, {k: v for k, v in ints.items() if k != "num"})
    bad = {**kern._arrays, "status": kern.status.astype(np.float64)}
    with pytest.raises(TypeError, match="status"):
        kl.descriptor(bad, ints)


@pytest.mark.parametrize("env_cls, kwargs", [
    (ACTSEnv, {}), (ACTSEnv, {"fidelity": "analytic"}), (FprEnv, {"fidelity": "ideal_thrust"})])
def test_descriptor_points_at_the_kernel_and_the_simulations_rows(env_cls, kwargs):
    envs = [env_cls(**kwargs) for _ in range(2)]
    kern = StepKernel(envs)
    for slot, name in enumerate(kl.ARRAYS):  # the table's order is the descriptor's
        arr = getattr(kern, name)
        assert kern.desc[slot] == arr.ctypes.data, name
        assert arr.dtype == kl.DTYPES[name] and arr.flags.c_contiguous, name
        if name in kl.ROW_ARRAYS:
            assert arr.shape[0] == kern.num, name
    assert kern.desc[kl.D_NUM] == 2 and kern.desc[kl.D_N] == kern.n
    assert kern.desc[kl.D_M] == kern.m and kern.desc[kl.D_K] == kern.coords.shape[2]
    assert kern.desc[kl.D_OBS_SIZE] == kern.obs.shape[1]
    assert kern.drivers is step_drivers(kern.analytic, kern.margin)  # the variant compiled
    for e, env in enumerate(envs):  # each simulation holds its rows: one memory
        held = env.sim.kernel_rows()
        assert set(held) <= set(kl.ROW_ARRAYS)
        for name, arr in held.items():
            row = getattr(kern, name)[e]
            assert arr.ctypes.data == row.ctypes.data and arr.shape == row.shape, name


def test_bound_rows_keep_the_simulations_values():
    env = ACTSEnv()
    sim = env.sim
    sim.bias_force[:] = 1.5
    rows = {name: np.zeros_like(arr) for name, arr in sim.kernel_rows().items()}
    sim.bind_kernel_rows(rows)
    assert sim.bias_force is rows["bias"] and np.all(rows["bias"] == 1.5)
    with pytest.raises(ValueError, match="command"):
        sim.bind_kernel_rows({**rows, "command": np.zeros(2)})
    with pytest.raises(ValueError, match="rows"):
        sim.bind_kernel_rows({"bias": rows["bias"]})
