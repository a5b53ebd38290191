"""MuJoCo's C API called from numba: the library, its functions, and raw pointers.

The compiled step (:mod:`multilift.envs.sim.onboard`, :mod:`multilift.envs.core.step_kernel`)
calls ``mj_step`` and ``mj_getState`` on the raw ``MjModel``/``MjData`` pointers of the
installed ``mujoco`` package, so that one env step is one Python call. This module is the
only place that knows how: it loads the package's shared library, declares the functions
by symbol name (so numba can cache the kernels), and turns integer addresses into
pointers.
"""

from __future__ import annotations

import os

import llvmlite.binding as llvm
import mujoco
import numba as nb
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

# MuJoCo's C mj_step, resolved by symbol name so that numba can cache the kernels.
llvm.load_library_permanently(
    os.path.join(os.path.dirname(mujoco.__file__), f"libmujoco.so.{mujoco.__version__}")
)
mj_step = types.ExternalFunction("mj_step", types.void(types.voidptr, types.voidptr))
mj_get_state = types.ExternalFunction(
    "mj_getState", types.void(types.voidptr, types.voidptr, types.voidptr, types.intc)
)
_STATE_TIME = int(mujoco.mjtState.mjSTATE_TIME)


@intrinsic
def as_void_pointer(typingctx, address):  # type: ignore[no-untyped-def]
    """Reinterpret an integer address as ``void*`` (for :func:`numba.carray`)."""

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return types.voidptr(address), codegen


@nb.njit(cache=True)
def read_clock(model_ptr: int, data_ptr: int) -> float:
    """``MjData.time`` (s), read through MuJoCo's ``mj_getState`` (no Python)."""
    out = np.empty(1)
    mj_get_state(model_ptr, data_ptr, as_void_pointer(out.ctypes.data), _STATE_TIME)
    return out[0]
