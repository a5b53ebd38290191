"""A desired shape that changes with time (``task.morph``): the formation at each instant.

The desired positions move from the configured shape P_0 to the morph's P_1 along
P(t) = P_0 + a(t) (P_1 - P_0), a the smoothstep of the elapsed fraction; the desired yaws
face the neighbours at P(t) (``desired.face_neighbours``) or stay the configured ones, and
the desired bearings are those of P(t). Only both ends are checked: the path may pass near
or through a configuration where the graph loses infinitesimal bearing rigidity (the
paper's singularities), which is what such a scenario studies.

Numpy only: nothing here imports MuJoCo.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from multilift.configs.formation_schema import MorphConfig
from multilift.envs.models import bearing as bm
from multilift.envs.models.formation import FormationModel

FloatArray = NDArray[np.float64]


class FormationMorph:
    """The desired formation along a morph.

    Args:
        model: The formation as configured (its desired shape is P_0).
        morph: The morph (end shape P_1, start time, duration).
        face_neighbours: Whether the desired yaws face the neighbours.

    Raises:
        ValueError: if the end shape is not a goal (not bearing rigid under the graph, or
            a desired bearing outside its cone), saying why.
    """

    def __init__(self, model: FormationModel, morph: MorphConfig,
                 face_neighbours: bool) -> None:
        self.start, self.model = model.desired_positions, model
        self.end = np.array(morph.positions, dtype=float)
        self.start_time, self.duration = morph.start_time_s, morph.duration_s
        self.face_neighbours = face_neighbours
        problem = self.at(self.start_time + self.duration).desired_problem()
        if problem is not None:
            raise ValueError(f"task.morph.positions is not a goal: {problem}")

    def fraction(self, time: float) -> float:
        """Smoothstep a = 3 x^2 - 2 x^3 of the elapsed fraction x in [0, 1] at ``time`` (s)."""
        x = min(max((time - self.start_time) / self.duration, 0.0), 1.0)
        return x * x * (3.0 - 2.0 * x)

    def at(self, time: float) -> FormationModel:
        """The model asked for the desired shape P(t) at ``time`` (s)."""
        pos = self.start + self.fraction(time) * (self.end - self.start)
        yaws = bm.facing_yaws(pos, self.model.edges) if self.face_neighbours \
            else self.model.desired_yaws
        return self.model.with_desired(pos, yaws)
