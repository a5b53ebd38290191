"""What the env core asks of a physics backend: the :class:`Physics` protocol.

In the spirit of dm_control's physics / task split, the env core
(:class:`~multilift.envs.core.base_env.TeamEnv`) never depends on a backend's class: it
builds one physics per env and drives it through this interface, and the step kernel
binds the per-copy rows it steps (:meth:`Physics.kernel_rows`). Three backends implement
it:

- :class:`~multilift.envs.sim.simulation.CableSimulation`: the MuJoCo cable scene (ACTS,
  Fly-Crane, cable teams);
- :class:`~multilift.envs.sim.fpr_simulation.FprSimulation`: the MuJoCo kinematic tree of
  the FPR (a ``CableSimulation`` with its own scene);
- :class:`~multilift.envs.analytic.simulation.AnalyticSimulation`: the taut-cable model
  (``fidelity="analytic"``), no MuJoCo.

The MuJoCo backends also expose ``model`` and ``data`` and can be randomised
(:class:`MujocoPhysics`). The step kernel also reads each backend's onboard-loop
constants (its quadrotor parameters, mixer and action-level code), which are the
flight layer's, not part of this interface.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from multilift.envs.flight.state_row import StateLayout

FloatArray = NDArray[np.float64]


@runtime_checkable
class Physics(Protocol):
    """A simulated team: n quadrotors, m links and a load, stepped by the step kernel.

    Attributes:
        n: Number of quadrotors.
        m: Number of links (cables; 0 for the FPR's rigid legs).
        n_substeps: Physics steps per control period.
        layout: Where the state row's entries lie (the kernel's readout).
        bias_force: Low-level force bias on each quadrotor (n, 3), N (a live row).
    """

    n: int
    m: int
    n_substeps: int
    layout: StateLayout
    bias_force: FloatArray

    @property
    def timestep(self) -> float:
        """Physics timestep (s)."""
        ...

    @property
    def dt(self) -> float:
        """Control period (s)."""
        ...

    @property
    def time(self) -> float:
        """Simulated time (s)."""
        ...

    def reset(
        self,
        quad_positions: FloatArray | None = None,
        load_position: FloatArray | None = None,
        load_quat: FloatArray | None = None,
        quad_quats: FloatArray | None = None,
        quad_velocities: FloatArray | None = None,
        load_velocity: FloatArray | None = None,
        rotor_thrusts: FloatArray | None = None,
        external_forces: FloatArray | None = None,
    ) -> None:
        """Reset to the given configuration (m, w x y z), at rest unless told."""
        ...

    def set_external_forces(
        self, quad_forces: FloatArray | None = None, load_force: FloatArray | None = None,
        load_torque: FloatArray | None = None,
    ) -> None:
        """Apply constant world-frame forces (N) and a load torque (N m)."""
        ...

    def physical_state(self) -> dict[str, FloatArray]:
        """The true state, SI units, world frame (the env's ``physical_state`` keys)."""
        ...

    def kernel_rows(self) -> dict[str, NDArray[np.generic]]:
        """The per-copy arrays the step kernel steps, by its names (live arrays)."""
        ...

    def bind_kernel_rows(self, rows: dict[str, NDArray[np.generic]]) -> None:
        """Hold the step kernel's rows of :meth:`kernel_rows` instead, keeping the values."""
        ...


@runtime_checkable
class MujocoPhysics(Physics, Protocol):
    """A MuJoCo backend: :class:`Physics` with its ``MjModel``, ``MjData`` and scales."""

    model: Any
    data: Any

    def set_physical_scales(self, payload_mass: float = 1.0,
                            quad_mass: FloatArray | float = 1.0, thrust: float = 1.0,
                            cable_length: float = 1.0, motor_time_constant: float = 1.0,
                            ) -> None:
        """Scale the physical parameters relative to the built model (1: as built)."""
        ...


if TYPE_CHECKING:  # the type checker proves that every backend implements the protocol
    from multilift.envs.analytic.simulation import AnalyticSimulation
    from multilift.envs.sim.fpr_simulation import FprSimulation
    from multilift.envs.sim.simulation import CableSimulation

    def _backends(cable: CableSimulation, tree: FprSimulation,
                  analytic: AnalyticSimulation) -> tuple[MujocoPhysics, MujocoPhysics, Physics]:
        return cable, tree, analytic
