"""The rotors of an X quadrotor: their layout and the mixer, from its config (numpy only).

One source for every backend: the MuJoCo scene puts its thrust motors where
:func:`rotor_layout` says (:mod:`multilift.envs.sim.builder`), the onboard loops allocate
with the inverse of :func:`mixer_matrix`, and the analytic backend's rotors apply
:func:`mixer_matrix` itself (:mod:`multilift.envs.analytic.dynamics`).
"""

from __future__ import annotations

import numpy as np

from multilift.configs.schema import QuadrotorConfig


def rotor_layout(q: QuadrotorConfig) -> tuple[np.ndarray, np.ndarray]:
    """Rotor positions in the body frame (4, 3), m, and drag-torque signs (4,) of an X quad.

    Rotors 0 and 2 spin counter-clockwise seen from above, so their drag reacts on the
    body as a torque about -z; rotors 1 and 3 spin clockwise (torque about +z).
    """
    angles = np.deg2rad(45.0 + 90.0 * np.arange(4))
    pos = q.arm_length * np.stack([np.cos(angles), np.sin(angles), np.zeros(4)], axis=1)
    signs = np.array([-1.0, 1.0, -1.0, 1.0])
    return pos, signs


def mixer_matrix(q: QuadrotorConfig) -> np.ndarray:
    """Matrix A with [f, tau_x, tau_y, tau_z] = A @ rotor_thrusts (4, 4): N and N m of N.

    The thrust of rotor k at p_k along the body z axis gives the torque p_k x f e_z =
    (p_y f, -p_x f, 0), and its drag sign_k k_m f about z: the MuJoCo motors' gear, so the
    onboard controller's allocation is exact by construction.
    """
    pos, signs = rotor_layout(q)
    return np.stack([np.ones(4), pos[:, 1], -pos[:, 0], signs * q.drag_coefficient])
