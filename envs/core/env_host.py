"""What the env's mixins use of :class:`~multilift.envs.core.base_env.TeamEnv`.

:class:`~multilift.envs.core.env_step.StepMixin` and
:class:`~multilift.envs.core.env_episode.EpisodeMixin` work on attributes that the env's
constructor sets and on methods that the env (or the other mixin) defines. This base
declares them, with their types, so that a type checker checks the mixins against the
env: annotations only, nothing here exists at run time.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from multilift.envs.core.action_map import ActionMap
    from multilift.envs.core.faults import FaultSchedule
    from multilift.envs.core.physics import Physics
    from multilift.envs.core.randomization import EpisodeDisturbance
    from multilift.envs.core.scenario import ScenarioConfig
    from multilift.envs.core.step_kernel import StepKernel
    from multilift.envs.core.team_task import TeamTask
    from multilift.envs.core.trajectories import Trajectory
    from multilift.envs.models.reference import Reference

FloatArray = NDArray[np.float64]


class TeamEnvHost:
    """The env's attributes and hooks that its mixins use (declared, not defined)."""

    # Set by the constructor (the config and the true model are the system's own types:
    # a cable team's SystemConfig and CableSystemModel, or the FPR's).
    config: Any
    truth: Any
    scenario: ScenarioConfig
    sim: Physics
    fidelity: str
    action_level: str
    action_map: ActionMap
    trajectory: Trajectory
    home: FloatArray
    angle_mask: NDArray[np.bool_]
    faults: FaultSchedule
    render_mode: str | None
    compute_capacity_margin: bool
    walls_on: bool
    observe_capacity_margin: bool
    task: TeamTask
    _noise_amplitude: FloatArray
    _timestep: float
    _constant_reference: bool
    # The episode: disturbances and its end.
    _disturbance_on: bool
    _episode_disturbance: EpisodeDisturbance
    _ended: bool
    _termination: str | None
    # The step kernel and this env's row in it (attach_kernel).
    _kernel: StepKernel
    _k: int
    _rows: NDArray[np.int64]
    tension_slice: slice
    _thrust_slice: slice

    np_random: np.random.Generator  # gymnasium.Env's

    # Methods the env and its mixins define (declared for the type checker only).
    if TYPE_CHECKING:
        def render(self) -> np.ndarray | None: ...  # noqa: D102

        def _static_thrusts(self, quad_pos: FloatArray, load_pos: FloatArray,
                            load_quat: FloatArray) -> FloatArray: ...

        def _positions_from_coordinates(
            self, q: FloatArray, cfg: Any
        ) -> tuple[FloatArray, FloatArray, FloatArray]: ...

        def _sense(self, ref: Reference | None, n_substeps: int | None = None) -> int: ...

        def _info(self, scalars: list[float]) -> dict[str, Any]: ...

        def draw_noise(self, out: FloatArray) -> None: ...  # noqa: D102

        def _apply_disturbances(self) -> None: ...
