"""BenchMARL tasks of the multi-agent systems: ``MultiliftTask.ACTS.get_from_yaml()``.

One task per system of :data:`multilift.envs.multiagent.SYSTEMS`, continuous actions, one
agent group ``"agents"`` and the global ``"state"`` (for MAPPO's and QMIX's centralised
critics). Every system is built as one
:class:`~multilift.marl.torchrl_env.TeamBatchEnv` of BenchMARL's ``num_envs`` teams, all
stepped in one compiled call. The config (:class:`TaskConfig`) ships as
``conf/task.yaml`` beside this module::

    from benchmarl.algorithms import MappoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models.mlp import MlpConfig
    from multilift.marl.benchmarl_tasks import MultiliftTask

    Experiment(task=MultiliftTask.ACTS.get_from_yaml(), algorithm_config=MappoConfig
               .get_from_yaml(), model_config=MlpConfig.get_from_yaml(),
               critic_model_config=MlpConfig.get_from_yaml(), seed=0,
               config=ExperimentConfig.get_from_yaml()).run()
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from benchmarl.environments.common import Task, TaskClass
from benchmarl.utils import _read_yaml_config
from torchrl.data import Composite
from torchrl.envs import EnvBase

from multilift.envs.multiagent import SYSTEMS
from multilift.marl.torchrl_env import TeamBatchEnv

#: The shipped task config.
CONFIG_PATH = Path(__file__).parent / "conf" / "task.yaml"


@dataclass
class TaskConfig:
    """A multilift task's config (BenchMARL type-checks a task's config with its dataclass).

    Attributes:
        max_cycles: Episode length in control periods (int >= 1).
        scenario: A scenario name or dict; ``None``: the system's default.
        action_level: ``thrust_vector``, ``acceleration``, ``velocity`` or ``rotor``;
            ``None``: the system config's.
        reward_mix: beta in [0, 1] (each agent's share of its own effort term).
    """

    max_cycles: int = 200
    scenario: Any = None
    action_level: str | None = None
    reward_mix: float = 0.0

    def env_kwargs(self) -> dict[str, Any]:
        """The env's keyword arguments (those left ``None`` are the env's defaults)."""
        return {key: value for key, value in asdict(self).items() if value is not None}


class MultiliftClass(TaskClass):
    """How BenchMARL builds and reads a multilift task's env."""

    @property
    def system(self) -> str:
        """The multi-agent system's name: the key of ``SYSTEMS`` spelt as the task."""
        return _SYSTEM_OF_TASK[self.name]

    def get_env_fun(self, num_envs: int, continuous_actions: bool, seed: int | None,
                    device: Any) -> Callable[[], EnvBase]:
        """A factory of the task's env: ``num_envs`` teams in one batch where there is one.

        Raises:
            ValueError: for discrete actions (the quadrotors' actions are continuous).
        """
        if not continuous_actions:
            raise ValueError(f"{self.name}: actions are continuous; continuous_actions must "
                             "be True")
        kwargs = TaskConfig(**copy.deepcopy(self.config)).env_kwargs()
        system = self.system
        return lambda: TeamBatchEnv(system, num_envs, seed=seed, device=device, **kwargs)

    def supports_continuous_actions(self) -> bool:
        """Continuous: normalised actions in [-1, 1]."""
        return True

    def supports_discrete_actions(self) -> bool:
        """No discrete actions."""
        return False

    def has_render(self, env: EnvBase) -> bool:
        """No rendering through BenchMARL (the batch renders nothing)."""
        return False

    def max_steps(self, env: EnvBase) -> int:
        """The episode length in control periods (``max_cycles``)."""
        return int(self.config["max_cycles"])

    def group_map(self, env: EnvBase) -> dict[str, list[str]]:
        """One group ``"agents"``: ``quad_0`` ... ``quad_{n-1}``."""
        return dict(env.group_map)

    def observation_spec(self, env: EnvBase) -> Composite:
        """Each group's ``observation`` (unbatched)."""
        return self._group_keys(env, keep="observation")

    def info_spec(self, env: EnvBase) -> Composite | None:
        """Each group's numeric ``info`` where the env has one (the PettingZoo path)."""
        spec = self._group_keys(env, keep="info")
        return spec if any(not spec[g].is_empty() for g in self.group_map(env)) else None

    def state_spec(self, env: EnvBase) -> Composite | None:
        """The global ``state`` (unbatched)."""
        return Composite({"state": env.full_observation_spec_unbatched["state"].clone()})

    def action_spec(self, env: EnvBase) -> Composite:
        """Each group's ``action`` (unbatched)."""
        return env.full_action_spec_unbatched

    def action_mask_spec(self, env: EnvBase) -> Composite | None:
        """No action masks."""
        return None

    @staticmethod
    def env_name() -> str:
        """The environment's name in BenchMARL's configs and logs."""
        return "multilift"

    def _group_keys(self, env: EnvBase, keep: str) -> Composite:
        spec = env.full_observation_spec_unbatched.clone()
        del spec["state"]
        for group in self.group_map(env):
            for key in list(spec[group].keys()):
                if key != keep:
                    del spec[group][key]
        return spec


class MultiliftTask(Task):
    """The multilift tasks, one per multi-agent system."""

    ACTS = None
    FLYCRANE = None
    FPR = None
    CABLETEAM = None
    BEARINGFORMATION = None

    @staticmethod
    def associated_class() -> type[MultiliftClass]:
        """The task class."""
        return MultiliftClass

    def get_from_yaml(self, path: str | None = None) -> TaskClass:
        """The task with its config read from ``path`` (default: the shipped ``task.yaml``).

        Raises:
            TypeError: for a config key that :class:`TaskConfig` does not have.
        """
        config = _read_yaml_config(str(path or CONFIG_PATH))
        return self.get_task(config=asdict(TaskConfig(**config)))


#: Task name (enum member) to system name.
_SYSTEM_OF_TASK = {name.upper(): name for name in SYSTEMS}
