"""The step kernel's analytic period: one copy's taut-cable period, state row and flags.

Compiled and inlined into the per-copy step of :mod:`~multilift.envs.core.step_kernel` at
``fidelity="analytic"``: :func:`~multilift.envs.analytic.period.run_period` on the copy's
state vector, its state row, and the divergence and contact flags.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from multilift.envs.analytic import period as analytic_period
from multilift.envs.core.kernel_layout import (
    C_GRAVITY,
    C_TIMESTEP,
    D_ADR,
    D_ANALYTIC_P,
    D_ANALYTIC_X,
    D_BIAS,
    D_COMMAND,
    D_CONSTS,
    D_LEVEL,
    D_M,
    D_MIXER_INV,
    D_N,
    D_NUM,
    D_OBSERVER,
    D_P_SIZE,
    D_PARAMS,
    D_SATURATED,
    D_X_SIZE,
    JIT,
    N_CONSTS,
    S_DIVERGED,
    S_LOAD_GROUND,
    S_QUAD_GROUND,
    S_QUAD_QUAD,
    S_SLACK,
    bools,
    f64,
    i64,
)
from multilift.envs.flight.control import N_PARAMS


@nb.njit(inline="always", **JIT)
def run_analytic_period(e: int, desc: np.ndarray, n_substeps: int, st: np.ndarray,
                     sc: np.ndarray) -> float:
    """Analytic backend: run copy e's period, read its state row, set its flags.

    Divergence: a non-finite state or a singular constraint solve. A slack cable flies on
    (it pulls or is slack, as MuJoCo's): no slack flag. Crash contacts: by geometry.
    Returns the time.
    """
    num, n, m = desc[D_NUM], desc[D_N], desc[D_M]
    x = f64(desc, D_ANALYTIC_X, (num, desc[D_X_SIZE]))[e]
    p = f64(desc, D_ANALYTIC_P, (desc[D_P_SIZE],))
    consts = f64(desc, D_CONSTS, (N_CONSTS,))
    ok, _ = analytic_period.run_period(
        x, p, n, m, n_substeps, desc[D_LEVEL], f64(desc, D_COMMAND, (num, n, 3))[e],
        f64(desc, D_BIAS, (num, n, 3))[e], f64(desc, D_PARAMS, (n, N_PARAMS)),
        f64(desc, D_MIXER_INV, (4, 4)), i64(desc, D_ADR, (n, 3)),
        f64(desc, D_OBSERVER, (num, n, 9))[e], consts[C_TIMESTEP], consts[C_GRAVITY],
        bools(desc, D_SATURATED, (num, n))[e])
    analytic_period.read_state(x, p, n, m, st)
    finite = ok
    for j in range(x.shape[0]):
        finite = finite and np.isfinite(x[j])
    sc[S_DIVERGED] = 0.0 if finite else 1.0
    sc[S_SLACK] = 0.0
    quad_ground, quad_quad, load_ground = analytic_period.contact_flags(x, p, n, m)
    sc[S_QUAD_GROUND] = 1.0 if quad_ground else 0.0
    sc[S_QUAD_QUAD] = 1.0 if quad_quad else 0.0
    sc[S_LOAD_GROUND] = 1.0 if load_ground else 0.0
    return x[0]

