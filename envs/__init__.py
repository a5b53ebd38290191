"""Environments, simulation and models of multilift.

Importing this package is cheap: the MuJoCo simulation lives in :mod:`multilift.envs.sim`
and the pure-numpy models in :mod:`multilift.envs.models`.
"""

from importlib import import_module
from typing import Any

from multilift.envs.gl_backend import configure_headless_gl

# Before any module of this package imports mujoco (all lie under this package): MuJoCo
# reads MUJOCO_GL once, at import.
configure_headless_gl()


#: The multi-agent layer, imported on first use (a string entry point, as the Gymnasium
#: ids are: importing this package stays free of MuJoCo).
_MULTIAGENT = "multilift.envs.multiagent"


def parallel_env(name: str, **kwargs: Any) -> Any:
    """PettingZoo env of system ``name``; see :func:`multilift.envs.multiagent.parallel_env`."""
    return import_module(_MULTIAGENT).parallel_env(name, **kwargs)


def parallel_vec_env(name: str, num_envs: int, **kwargs: Any) -> Any:
    """Batched multi-agent env; see :func:`multilift.envs.multiagent.parallel_vec_env`."""
    return import_module(_MULTIAGENT).parallel_vec_env(name, num_envs, **kwargs)
