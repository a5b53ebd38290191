"""Bearing-rigid formations of quadrotors: bearings, the rigidity matrix, rank tests, graphs.

Each agent i has the state q_i = [p_i, psi_i] in R^3 x S^1 (position in m, yaw in rad); the
stacked state is q = [q_1, ..., q_n] (4n numbers, agent-major: columns 4i..4i+2 are p_i,
column 4i+3 is psi_i). A directed edge (i, j) is agent i measuring agent j, in its own frame:

    beta_ij = R_i^T p_ij / d_ij,   p_ij = p_j - p_i,   d_ij = |p_ij|,   R_i = Rz(psi_i)   (1)

(yaw-only rotation: the onboard attitude loop levels the camera). The bearing kinematics are
beta_dot = B(q) q_dot with the bearing rigidity matrix B (3m x 4n). Its kernel always holds
five trivial motions: the 3 translations, the collective rotation about z (positions rotate
about z and every yaw turns at the same rate) and the scaling of the formation (the paper's
eq. 3). The framework is infinitesimally bearing rigid iff the kernel is only those, i.e.
rank B = 4n - 5 (Zelazo, Franchi, Robuffo Giordano; Schiano et al. 2016).

Numpy only: nothing here imports MuJoCo.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Dimension of the trivial kernel of B: 3 translations, 1 collective yaw, 1 scaling.
TRIVIAL_KERNEL_DIM = 5
_E3 = np.array([0.0, 0.0, 1.0])
#: Distance (m) under which two agents of an edge count as coincident (bearing undefined).
MIN_EDGE_LENGTH_M = 1e-9


def _rot_z(yaws: FloatArray) -> FloatArray:
    """Rotations Rz(psi) (n, 3, 3) of yaws (n,) in rad."""
    c, s = np.cos(yaws), np.sin(yaws)
    out = np.zeros((yaws.shape[0], 3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1] = c, -s, s, c
    out[:, 2, 2] = 1.0
    return out


def check_edges(edges: ArrayLike, n_agents: int) -> IntArray:
    """Validate a directed edge list and return it as an int array (m, 2).

    Args:
        edges: pairs (i, j): agent i measures agent j.
        n_agents: number of agents n.

    Returns:
        The edges, shape (m, 2), dtype int64.

    Raises:
        ValueError: if an edge is not a pair of agent indices in [0, n), is a self-loop, or
            appears twice.
    """
    arr = np.asarray(edges)
    if arr.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if arr.ndim != 2 or arr.shape[1] != 2 or not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"edges must be integer pairs (m, 2), got shape {arr.shape} "
                         f"dtype {arr.dtype}")
    arr = arr.astype(np.int64)
    if arr.min() < 0 or arr.max() >= n_agents:
        raise ValueError(f"edge indices must be in [0, {n_agents}), got {arr.min()}..{arr.max()}")
    if np.any(arr[:, 0] == arr[:, 1]):
        raise ValueError(f"self-loop edge(s) {arr[arr[:, 0] == arr[:, 1]].tolist()}")
    if len({tuple(e) for e in arr.tolist()}) != arr.shape[0]:
        raise ValueError("duplicate directed edges")
    return arr


def _check_state(positions: ArrayLike, yaws: ArrayLike) -> tuple[FloatArray, FloatArray]:
    p = np.asarray(positions, dtype=float)
    psi = np.asarray(yaws, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"positions must be (n, 3) in m, got shape {p.shape}")
    if psi.shape != (p.shape[0],):
        raise ValueError(f"yaws must be (n,) = ({p.shape[0]},) in rad, got shape {psi.shape}")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(psi))):
        raise ValueError("positions and yaws must be finite")
    return p, psi


def _edge_geometry(p: FloatArray, edges: IntArray) -> tuple[FloatArray, FloatArray]:
    """World-frame unit vectors g_ij (m, 3) and distances d_ij (m,) of the edges."""
    rel = p[edges[:, 1]] - p[edges[:, 0]]
    dist = np.linalg.norm(rel, axis=1)
    if np.any(dist < MIN_EDGE_LENGTH_M):
        bad = edges[dist < MIN_EDGE_LENGTH_M].tolist()
        raise ValueError(f"coincident agents on edge(s) {bad}: bearing undefined")
    return rel / dist[:, None], dist


def bearings(positions: ArrayLike, yaws: ArrayLike, edges: ArrayLike) -> FloatArray:
    """Bearings beta_ij = R_i^T (p_j - p_i) / d_ij in agent i's frame (eq. 1).

    Args:
        positions: agent positions (n, 3), m.
        yaws: agent yaws (n,), rad.
        edges: directed edges (m, 2), (i, j) = agent i measures agent j.

    Returns:
        Unit bearings (m, 3), row k for edge k.
    """
    p, psi = _check_state(positions, yaws)
    e = check_edges(edges, p.shape[0])
    g, _ = _edge_geometry(p, e)
    rot = _rot_z(psi)
    return np.einsum("kba,kb->ka", rot[e[:, 0]], g)  # R_i^T g_ij


def edge_distances(positions: ArrayLike, edges: ArrayLike) -> FloatArray:
    """Distances d_ij = |p_j - p_i| (m,) of the edges, m."""
    p = np.asarray(positions, dtype=float)
    e = check_edges(edges, p.shape[0])
    return _edge_geometry(p, e)[1]


def rigidity_matrix(positions: ArrayLike, yaws: ArrayLike, edges: ArrayLike) -> FloatArray:
    """Bearing rigidity matrix B = d beta / d q (3m x 4n), q stacked agent-major [p_i, psi_i].

    Row block k (edge (i, j)), from eq. (1) with P_ij = I - g_ij g_ij^T:

        d beta_ij / d p_j   =  R_i^T P_ij / d_ij,
        d beta_ij / d p_i   = -R_i^T P_ij / d_ij,
        d beta_ij / d psi_i = -e3 x beta_ij   (d Rz(psi)^T / d psi = -[e3]x Rz(psi)^T).

    Args:
        positions: agent positions (n, 3), m.
        yaws: agent yaws (n,), rad.
        edges: directed edges (m, 2).

    Returns:
        B, shape (3m, 4n); units 1/m in the position columns, 1/rad in the yaw columns.
    """
    p, psi = _check_state(positions, yaws)
    e = check_edges(edges, p.shape[0])
    n, m = p.shape[0], e.shape[0]
    g, dist = _edge_geometry(p, e)
    rot = _rot_z(psi)
    proj = np.eye(3)[None] - g[:, :, None] * g[:, None, :]
    blocks = np.einsum("kba,kbc->kac", rot[e[:, 0]], proj) / dist[:, None, None]
    beta = np.einsum("kba,kb->ka", rot[e[:, 0]], g)
    out = np.zeros((3 * m, 4 * n))
    for k, (i, j) in enumerate(e):
        rows = slice(3 * k, 3 * k + 3)
        out[rows, 4 * i:4 * i + 3] -= blocks[k]
        out[rows, 4 * j:4 * j + 3] += blocks[k]
        out[rows, 4 * i + 3] = -np.cross(_E3, beta[k])
    return out


def trivial_motions(positions: ArrayLike) -> FloatArray:
    """The five motions that leave every bearing unchanged, as columns (4n, 5).

    Columns: translations along x, y, z (m/s), the collective yaw rotation about z through
    the centroid (p_i_dot = e3 x (p_i - c), psi_i_dot = 1) and the scaling about the
    centroid (p_i_dot = p_i - c). Not normalised.
    """
    p = np.asarray(positions, dtype=float)
    n = p.shape[0]
    rel = p - p.mean(axis=0)
    out = np.zeros((n, 4, TRIVIAL_KERNEL_DIM))
    for axis in range(3):
        out[:, axis, axis] = 1.0
    out[:, :3, 3] = np.cross(_E3, rel)
    out[:, 3, 3] = 1.0
    out[:, :3, 4] = rel
    return out.reshape(4 * n, TRIVIAL_KERNEL_DIM)


def _rank(matrix: FloatArray, rtol: float) -> int:
    if matrix.size == 0:
        return 0
    sv = np.linalg.svd(matrix, compute_uv=False)
    return int(np.sum(sv > rtol * max(sv[0], 1e-300))) if sv[0] > 0 else 0


def kernel_dimension(positions: ArrayLike, yaws: ArrayLike, edges: ArrayLike,
                     rtol: float = 1e-9) -> int:
    """Dimension of ker B (4n - rank B); singular values below ``rtol * s_max`` count as 0."""
    b = rigidity_matrix(positions, yaws, edges)
    return b.shape[1] - _rank(b, rtol)


def rigidity_singular_value(positions: ArrayLike, yaws: ArrayLike, edges: ArrayLike) -> float:
    """The smallest singular value of B beyond its trivial kernel: sigma_(4n-5) of B.

    B's singular values in decreasing order, the (4n - 5)-th: the last of a rigid
    framework's non-zero ones (the five trivial motions give zeros). It falls to zero where
    the framework loses infinitesimal bearing rigidity (a singularity), so its minimum
    along a run says how near the run passed to one. Units: those of B (1/m on the
    position columns, 1/rad on the yaw columns); it scales as 1/size with the formation.

    Args:
        positions: agent positions (n, 3), m.
        yaws: agent yaws (n,), rad.
        edges: directed edges (m, 2).

    Returns:
        sigma_(4n-5) >= 0 (0 when B has fewer than 4n - 5 singular values).
    """
    b = rigidity_matrix(positions, yaws, edges)
    k = b.shape[1] - TRIVIAL_KERNEL_DIM
    sv = np.linalg.svd(b, compute_uv=False)
    return float(sv[k - 1]) if 0 < k <= sv.size else 0.0


def is_bearing_rigid(positions: ArrayLike, yaws: ArrayLike, edges: ArrayLike,
                     rtol: float = 1e-9) -> bool:
    """Infinitesimal bearing rigidity: rank B = 4n - 5 (kernel = the trivial motions only).

    Args:
        positions: agent positions (n, 3), m; n >= 2.
        yaws: agent yaws (n,), rad.
        edges: directed edges (m, 2).
        rtol: relative singular-value tolerance of the rank test.

    Returns:
        True iff the framework is infinitesimally bearing rigid.
    """
    return non_rigidity_reason(positions, yaws, edges, rtol) is None


def non_rigidity_reason(positions: ArrayLike, yaws: ArrayLike, edges: ArrayLike,
                        rtol: float = 1e-9) -> str | None:
    """Why a framework is not infinitesimally bearing rigid, or None when it is.

    The message names the rank, the kernel dimension against the 5 trivial motions, and the
    agents that measure nobody (their yaw is then unobservable).
    """
    p, _ = _check_state(positions, yaws)
    n = p.shape[0]
    if n < 2:
        return f"a formation needs at least 2 agents, got {n}"
    e = check_edges(edges, n)
    b = rigidity_matrix(positions, yaws, e)
    rank = _rank(b, rtol)
    kernel = 4 * n - rank
    if kernel == TRIVIAL_KERNEL_DIM:
        return None
    msg = (f"not infinitesimally bearing rigid: rank B = {rank} < 4n - 5 = {4 * n - 5} "
           f"(n = {n}, {e.shape[0]} edges); kernel dimension {kernel} > 5 "
           f"(3 translations + collective yaw + scaling), {kernel - 5} extra motion(s)")
    blind = sorted(set(range(n)) - set(e[:, 0].tolist()))
    if blind:
        msg += f"; agent(s) {blind} measure no bearing, so their yaw is unobservable"
    return msg


def assert_bearing_rigid(positions: ArrayLike, yaws: ArrayLike, edges: ArrayLike,
                         rtol: float = 1e-9) -> None:
    """Raise ``ValueError`` with :func:`non_rigidity_reason` if the framework is not rigid."""
    reason = non_rigidity_reason(positions, yaws, edges, rtol)
    if reason is not None:
        raise ValueError(reason)


def complete_graph(n: int) -> IntArray:
    """Every ordered pair (i, j), i != j: n (n - 1) edges."""
    if n < 2:
        raise ValueError(f"n must be >= 2, got {n}")
    return np.array([(i, j) for i in range(n) for j in range(n) if i != j], dtype=np.int64)


def previous_two_graph(n: int) -> IntArray:
    """Sparse graph: agents 0 and 1 see each other, agent i >= 2 sees agents i - 1 and i - 2.

    2n - 2 edges; generically minimally rigid (rank 3 for the pair, +4 per added agent, whose
    two bearings fix its position and yaw): 4n - 4 rows of constraints for rank 4n - 5.
    """
    if n < 2:
        raise ValueError(f"n must be >= 2, got {n}")
    pairs = [(0, 1), (1, 0)] + [(i, i - k) for i in range(2, n) for k in (1, 2)]
    return np.array(pairs, dtype=np.int64)


def cyclic_graph(n: int, neighbours: int = 3) -> IntArray:
    """Agent i sees agents i + 1, ..., i + ``neighbours`` (mod n): n * neighbours edges.

    Every agent measures the same number of bearings (a uniform layout for per-agent
    observations); with ``neighbours`` = n - 1 it is the complete graph.
    """
    if n < 2 or not 1 <= neighbours < n:
        raise ValueError(f"cyclic graph needs n >= 2 and 1 <= neighbours < n, got n = {n}, "
                         f"neighbours = {neighbours}")
    return np.array([(i, (i + s) % n) for i in range(n) for s in range(1, neighbours + 1)],
                    dtype=np.int64)


def nearest_graph(positions: ArrayLike, neighbours: int = 2) -> IntArray:
    """Agent i sees its ``neighbours`` nearest agents (positions (n, 3), m; ties by index)."""
    p = np.asarray(positions, dtype=float)
    n = p.shape[0]
    if not 1 <= neighbours < n:
        raise ValueError(f"nearest graph needs 1 <= neighbours < n = {n}, got {neighbours}")
    dist = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.diag(np.full(n, np.inf))
    order = np.argsort(dist, axis=1, kind="stable")[:, :neighbours]
    return np.array([(i, int(j)) for i in range(n) for j in sorted(order[i])], dtype=np.int64)


def facing_yaws(positions: ArrayLike, edges: ArrayLike) -> FloatArray:
    """Yaws (n,), rad, that turn each agent's body x to the mean direction of those it sees.

    An agent that sees nobody keeps yaw 0.
    """
    p = np.asarray(positions, dtype=float)
    e = check_edges(edges, p.shape[0])
    g, _ = _edge_geometry(p, e)
    mean = np.zeros((p.shape[0], 3))
    np.add.at(mean, e[:, 0], g)
    return np.arctan2(mean[:, 1], mean[:, 0])


def in_field_of_view(bearing: ArrayLike, half_angle: float | None) -> NDArray[np.bool_]:
    """Whether bearings (..., 3) lie in the camera cone of ``half_angle`` (rad) about body x.

    ``None`` is an omnidirectional sensor (everything is seen).
    """
    b = np.asarray(bearing, dtype=float)
    if half_angle is None:
        return np.ones(b.shape[:-1], dtype=bool)
    return b[..., 0] >= np.cos(half_angle) * np.linalg.norm(b, axis=-1)


def kernel_velocities(positions: ArrayLike, center: ArrayLike, velocity: ArrayLike,
                      yaw_rate: float, scale_rate: float) -> FloatArray:
    """Agent velocities (n, 4) of a manoeuvre in the kernel of B (paper, eq. 3).

    p_i_dot = v_F + psi_dot_F e3 x (p_i - c) + (s_dot / s) (p_i - c) (m/s) and
    psi_i_dot = psi_dot_F (rad/s): a translation, a rotation about z through c and a
    scaling about c, none of which changes a bearing.

    Args:
        positions: Agent positions (n, 3), m.
        center: The formation's centre c (3,), m.
        velocity: v_F (3,), m/s.
        yaw_rate: psi_dot_F, rad/s.
        scale_rate: s_dot / s, 1/s.
    """
    rel = np.asarray(positions, dtype=float) - np.asarray(center, dtype=float)
    out = np.empty((rel.shape[0], 4))
    out[:, :3] = np.asarray(velocity, dtype=float) + yaw_rate * np.cross(_E3, rel) \
        + scale_rate * rel
    out[:, 3] = yaw_rate
    return out


def generic_formation(n: int, rng: np.random.Generator, scale_m: float = 2.0,
                      min_separation_m: float = 0.5) -> tuple[FloatArray, FloatArray]:
    """Random generic positions (n, 3) in a cube of side ``scale_m`` and yaws (n,) in (-pi, pi].

    Positions are redrawn until every pair is at least ``min_separation_m`` apart.
    """
    for _ in range(1000):
        p = rng.uniform(-scale_m / 2, scale_m / 2, size=(n, 3))
        gaps = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(n) * 1e9
        if gaps.min() >= min_separation_m:
            return p, rng.uniform(-np.pi, np.pi, size=n)
    raise ValueError(f"cannot place {n} agents {min_separation_m} m apart in a "
                     f"{scale_m} m cube")


_GRAPHS = {"complete": complete_graph, "previous_two": previous_two_graph,
           "cyclic": cyclic_graph}


def rigid_graph(n: int, kind: str = "previous_two", seed: int = 0,
                trials: int = 3) -> IntArray:
    """A directed graph of ``kind`` for n agents, checked rigid at random generic formations.

    Args:
        n: number of agents (>= 2).
        kind: ``"complete"``, ``"previous_two"`` or ``"cyclic"`` (three neighbours).
        seed: seed of the generic formations used for the check.
        trials: number of random formations that must all be rigid.

    Returns:
        The edges (m, 2).

    Raises:
        ValueError: for an unknown kind, or if a check formation is not rigid.
    """
    if kind not in _GRAPHS:
        raise ValueError(f"unknown graph kind {kind!r}; choose from {sorted(_GRAPHS)}")
    edges = _GRAPHS[kind](n)
    rng = np.random.default_rng(seed)
    for _ in range(trials):
        p, psi = generic_formation(n, rng)
        assert_bearing_rigid(p, psi, edges)
    return edges


def bearing_error(measured: ArrayLike, desired: ArrayLike) -> float:
    """Bearing error sqrt(sum_ij |beta_ij - beta*_ij|^2) over all edges (dimensionless)."""
    diff = np.asarray(measured, dtype=float) - np.asarray(desired, dtype=float)
    return float(np.sqrt(np.sum(diff * diff)))


def rms_bearing_error(measured: ArrayLike, desired: ArrayLike) -> float:
    """RMS bearing error per edge sqrt(mean_ij |beta_ij - beta*_ij|^2) (about rad).

    Comparable across graphs of different sizes (the env's and the metrics' error).
    """
    diff = np.asarray(measured, dtype=float) - np.asarray(desired, dtype=float)
    return float(np.sqrt(np.sum(diff * diff) / max(diff.shape[0], 1)))


__all__ = [
    "TRIVIAL_KERNEL_DIM", "assert_bearing_rigid", "bearing_error", "bearings", "check_edges",
    "complete_graph", "cyclic_graph", "edge_distances", "facing_yaws", "generic_formation",
    "in_field_of_view", "is_bearing_rigid", "kernel_dimension", "kernel_velocities",
    "nearest_graph", "non_rigidity_reason", "previous_two_graph", "rigid_graph",
    "rigidity_matrix", "rigidity_singular_value", "rms_bearing_error", "trivial_motions",
]
