"""The Flying Parallel Robot's simulation: the shared quadrotor core on the FPR's tree.

:class:`FprSimulation` is a :class:`~multilift.envs.sim.simulation.CableSimulation` whose
scene is :func:`~multilift.envs.sim.fpr_builder.build_fpr_spec` (no cables; the load is
the platform) and whose quadrotors sit on ball joints at the legs' ends: the onboard
loops and the state readers take their world pose and velocity from their onboard
sensors (``mount = "ball"``), so every action level and both fidelities run through the
same compiled step as the cable systems.
"""

from __future__ import annotations

from typing import cast

import mujoco
import numpy as np
from numpy.typing import NDArray

from multilift.configs.fpr_schema import FprConfig
from multilift.envs.models.fpr import FprModel
from multilift.envs.models.rotations import quats_to_rots
from multilift.envs.sim.builder import SceneNames
from multilift.envs.sim.fpr_builder import FprNames, build_fpr_spec, reduced_indices, tree_qpos
from multilift.envs.sim.simulation import CableSimulation

FloatArray = NDArray[np.float64]


class FprSimulation(CableSimulation):
    """MuJoCo simulation of the FPR (see the module docstring).

    Arguments are those of :class:`CableSimulation`, with an :class:`FprConfig`; the
    quadrotor positions place the legs (their elevations are read from them).
    """

    mount = "ball"

    def _build_spec(self, cfg: FprConfig, quad_positions: FloatArray,  # type: ignore[override]
                    load_position: FloatArray, load_quat: FloatArray, fidelity: str,
                    meas_rate_hz: float | None, meas_latency_s: float,
                    ) -> tuple[mujoco.MjSpec, SceneNames]:
        spec, self.fpr_names = build_fpr_spec(cfg, fidelity, meas_rate_hz, meas_latency_s)
        self.geometry = FprModel.from_config(cfg)
        return spec, FprNames.scene()

    def _index_model(self) -> None:
        super()._index_model()
        self._q_idx, self._v_idx = reduced_indices(self.model)
        self._leg_qadr = self._q_idx[7:].copy()
        self._tool_force_adr = int(
            self.model.sensor_adr[self.model.sensor(self.fpr_names.tool_force).id])
        self._tip_site = int(self.model.site(self.fpr_names.end_effector).id)

    def _set_configuration(
        self, quad_positions: FloatArray | None, load_position: FloatArray | None,
        load_quat: FloatArray | None, quad_quats: FloatArray | None,
        quad_velocities: FloatArray | None, load_velocity: FloatArray | None,
    ) -> None:
        """The tree's qpos of the platform pose and the legs to the given quadrotors.

        Without positions: the home configuration. Quadrotor velocities are not free on
        the tree (the legs set them); only a platform velocity is taken.
        """
        cfg = cast(FprConfig, self.cfg)  # the FPR's (the base types it a SystemConfig)
        pos = np.asarray(cfg.home_position if load_position is None else load_position, float)
        quat = np.array([1.0, 0.0, 0.0, 0.0]) if load_quat is None else np.asarray(load_quat)
        if quad_positions is None:
            theta = np.full(3, np.deg2rad(cfg.leg.home_angle_deg))
        else:
            x, _ = self.geometry.coordinates(quad_positions, np.zeros((3, 3)), pos,
                                             np.zeros(3), quats_to_rots(quat), np.zeros(3))
            theta = x[6:]
        q = np.concatenate([pos, quat / np.linalg.norm(quat), theta])
        self.data.qpos[:] = tree_qpos(self.model, q, quad_quats)
        if load_velocity is not None:
            self.data.qvel[self._load_vadr: self._load_vadr + 3] = load_velocity

    def leg_angles(self) -> FloatArray:
        """The hinges' angles (3,), rad: each leg's elevation above the platform plane."""
        return self.data.qpos[self._leg_qadr]  # an index array: a copy

    def tool_force(self) -> float:
        """Normal contact force on the tool's tip (N), from its touch sensor."""
        return float(self.data.sensordata[self._tool_force_adr])

    def external_wrench(self, tool_force: float | None = None) -> FloatArray:
        """True force (N, world) and torque (N m, world, about the platform centre) (6,).

        The applied wrench on the platform (``xfrc_applied``: the scenario's disturbance)
        plus the tool's contact force, normal to the horizontal plate, at the tip.

        Args:
            tool_force: :meth:`tool_force` if already read this step (N); None reads it.
        """
        d, body = self.data, self._load_body
        wrench = d.xfrc_applied[body].copy()
        force = self.tool_force() if tool_force is None else tool_force
        if force > 0.0:
            ax, ay, az = (d.site_xpos[self._tip_site] - d.xpos[body]).tolist()
            # arm x (0, 0, force), in np.cross's order of operations (same bits, ~20x faster)
            wrench[2] += force
            wrench[3] += ay * force - az * 0.0
            wrench[4] += az * 0.0 - ax * force
            wrench[5] += ax * 0.0 - ay * 0.0
        return wrench

    def physical_state(self) -> dict[str, FloatArray]:
        """The true state: :meth:`CableSimulation.physical_state` plus ``leg_angle``.

        The load is the platform; there are no cables; ``leg_angle`` (3,) is in rad.
        """
        state = super().physical_state()
        state["leg_angle"] = self.leg_angles()
        return state
