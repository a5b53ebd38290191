"""multilift: teams of quadrotors that carry one load together.

``import multilift`` registers the Gymnasium ids (``multilift/ACTS-v1``,
``multilift/FlyCrane-v1``, ...) with lazy entry points: it imports neither MuJoCo nor
torch. The sub-packages are :mod:`multilift.envs` (models, simulation, environments),
:mod:`multilift.controllers` (classical baselines), :mod:`multilift.evaluation`
(metrics, benchmark runner, CLI) and :mod:`multilift.training`.
"""

from multilift.envs.registration import register_envs

__version__ = "0.1.0"

register_envs()

__all__ = ["__version__", "register_envs"]
