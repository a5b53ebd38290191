"""Numpy models: geometry, kinematics, statics, dynamics, wrench analysis.

Nothing here imports MuJoCo: controllers build on these models only. A few hot closed
forms (the systems' coordinates, one step of the square-W capacity margin) are numba
functions on plain arrays, shared by the numpy API and the env's compiled step.
"""

from typing import Literal, TypedDict


class JitOptions(TypedDict):
    """The options every kernel of the package passes to ``numba.njit`` (typed for mypy)."""

    cache: bool
    error_model: Literal["python", "numpy"]


#: Kernels cache on disk and follow numpy's error model (x / 0 is inf, not an exception).
JIT: JitOptions = {"cache": True, "error_model": "numpy"}
