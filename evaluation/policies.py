"""One evaluation path for baselines and learned policies: ``predict(obs, ...)``.

Anything with stable-baselines3's ``predict(observation, state, episode_start,
deterministic) -> (action, state)`` can be evaluated. :class:`ControllerPolicy` gives a
classical controller that interface: it reads the env's measurement and reference (what
the real robot would have) and returns the normalised action. :class:`PolicyRun` is a
trained policy with the record of the env it was trained in (``run.json``, written by
``multilift train``), so that the benchmark rebuilds exactly that env.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from multilift.controllers.base import Controller
from multilift.envs.core.observation_layout import first_difference, layout_record
from multilift.envs.wrappers.residual import baseline_action
from multilift.evaluation.residual import residual_env

#: The file a training run writes beside its model.
RUN_RECORD = "run.json"
#: ``run.json``'s ``backend`` of a run trained with RLlib.
RLLIB_BACKEND = "rllib"
#: Gymnasium id of each system name of the CLI.
SYSTEM_IDS = {"acts": "multilift/ACTS-v0", "flycrane": "multilift/FlyCrane-v0",
              "fpr": "multilift/FPR-v0", "formation": "multilift/BearingFormation-v0",
              "cableteam": "multilift/CableTeam-v0"}


class Policy(Protocol):
    """The stable-baselines3 ``predict`` interface."""

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return the action for ``observation`` and the recurrent state."""
        ...


class ControllerPolicy:
    """Adapter: a :class:`Controller` flying an env, behind ``predict``.

    Args:
        controller: The baseline.
        env: The env it flies (its ``unwrapped`` gives measurement, reference and the
            action map).
    """

    def __init__(self, controller: Controller, env: Any) -> None:
        self.controller = controller
        self.env = env.unwrapped
        if self.env.action_level != controller.action_level:
            raise ValueError(
                f"controller outputs {controller.action_level!r} but the env's "
                f"action_level is {self.env.action_level!r}"
            )
        if hasattr(controller, "set_faults"):  # agent-level faults (comm, own sensors)
            controller.set_faults(self.env.scenario.faults)

    def reset(self) -> None:
        """Reset the controller before an episode."""
        self.controller.reset()

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Normalised action of the controller for the env's present measurement."""
        return baseline_action(self.controller, self.env), state

    def diagnostics(self) -> dict[str, Any]:
        """What the controller estimates, for the metrics (the FPR's wrench observer).

        ``wrench_estimate`` (6,): force (N, world) and torque (N m, world) on the load;
        ``desired_contact_force_n``: the push its desired wrench asks (N, along -z).
        Empty for controllers without an estimator.
        """
        get = getattr(self.controller, "wrench_estimate", None)
        estimate = get() if get is not None else None
        if estimate is None:
            return {}
        return {"wrench_estimate": np.asarray(estimate)[0],
                "desired_contact_force_n": -float(self.controller.desired_wrench[2])}


@dataclass
class PolicyRun:
    """A trained policy and the env it was trained in.

    Attributes:
        name: The row label in results, ``policy:<run folder name>``.
        policy: The loaded model (``predict``).
        env_id: Gymnasium id it was trained on.
        env_kwargs: Every env argument of the training run.
        residual: The residual settings (``controller``, ``scale``, ``policy_repeat``,
            ``gains``), or ``None``.
        record: The whole ``run.json``.
        multi_agent: The ``multi_agent`` block of a shared policy (its env gives one row
            per agent, :class:`~multilift.envs.multiagent.rows.TeamRowsWrapper`), or
            ``None``.
    """

    name: str
    policy: Policy
    env_id: str
    env_kwargs: dict[str, Any]
    residual: dict[str, Any] | None
    record: dict[str, Any]
    multi_agent: dict[str, Any] | None = None

    @property
    def system(self) -> str:
        """The CLI system name (``acts``, ``flycrane``, ``fpr``, ``formation``)."""
        return next(s for s, i in SYSTEM_IDS.items() if i == self.env_id)

    @property
    def scenario(self) -> str | dict[str, Any]:
        """The scenario it was trained on (the system's hover if none was named)."""
        return self.env_kwargs.get("scenario", f"{self.system}/hover")

    def make_env(self, scenario: str | dict[str, Any] | None = None,
                 **extra: Any) -> gym.Env:
        """The training env (optionally on another scenario), residual wrapper included.

        Raises:
            ValueError: if the env's spaces differ from the policy's, saying what differs,
                or its observation layout from the one the run recorded (``run.json``'s
                ``observation_layout``, where present), naming the first differing entry.
        """
        kwargs = {**self.env_kwargs, **extra}
        if scenario is not None:
            kwargs["scenario"] = scenario
        env = gym.make(self.env_id, **kwargs)
        self._check_layout(env)
        ours = env.observation_space, env.action_space
        if self.multi_agent is not None:
            from multilift.envs.multiagent.rows import TeamRowsWrapper

            env = TeamRowsWrapper(env, self.multi_agent)
            ours = env.agent_observation_space, env.agent_action_space
        spaces = getattr(self.policy, "observation_space", None), getattr(
            self.policy, "action_space", None)
        for what, theirs, ours_space in (("observation", spaces[0], ours[0]),
                                         ("action", spaces[1], ours[1])):
            if theirs is not None and theirs.shape != ours_space.shape:
                env.close()
                raise ValueError(
                    f"policy {self.name}: its {what} space {theirs.shape} differs from the "
                    f"env's {ours_space.shape} built from its run record ({self.env_id}, "
                    f"{self.env_kwargs}); the record does not match the model")
        if self.residual:
            env = residual_env(env, **self.residual)
        return env

    def _check_layout(self, env: gym.Env) -> None:
        """Refuse an env whose observation entries differ from the recorded ones by name.

        Old run records (without ``observation_layout``) and envs without a named layout
        are not checked.
        """
        recorded, ours = self.record.get("observation_layout"), layout_record(env)
        if recorded is None or ours is None:
            return
        difference = first_difference(recorded, ours)
        if difference is not None:
            env.close()
            raise ValueError(
                f"policy {self.name}: its observation layout differs from the env's built "
                f"from its run record ({self.env_id}, {self.env_kwargs}) at {difference}; the "
                "policy was trained on another observation")


def load_policy_run(path: str | Path) -> PolicyRun:
    """Load a trained policy: a run folder, or its ``model.zip`` (with ``run.json`` beside).

    A run of ``multilift train --backend rllib`` (``"backend": "rllib"`` in ``run.json``)
    loads its RLlib checkpoint (:mod:`multilift.evaluation.rllib_policy`).

    Raises:
        ValueError: naming the missing or unreadable file.
        RuntimeError: if stable-baselines3 is not installed.
    """
    p = Path(path)
    folder = p if p.is_dir() else p.parent
    record_path = folder / RUN_RECORD
    if record_path.is_file() and _read_record(record_path)[0].get("backend") == RLLIB_BACKEND:
        return _load_rllib_run(folder, record_path)
    model_path = folder / "model.zip" if p.is_dir() else p
    if not model_path.is_file():
        raise ValueError(f"--policy {str(path)!r}: no model file at {model_path}")
    if not record_path.is_file():
        raise ValueError(f"--policy {str(path)!r}: no {RUN_RECORD} beside the model; it is "
                         "written by `multilift train` and says which env to rebuild")
    record, env_id, env_kwargs = _read_record(record_path)
    policy = load_sb3_policy(model_path, record.get("algorithm"))
    multi_agent = record.get("multi_agent")
    if multi_agent:
        from multilift.envs.multiagent.rows import SharedTeamPolicy

        policy = SharedTeamPolicy(policy)
    return PolicyRun(f"policy:{folder.name}", policy, env_id, env_kwargs,
                     record.get("residual"), record, multi_agent or None)


def _read_record(record_path: Path) -> tuple[dict[str, Any], str, dict[str, Any]]:
    """The run record, its env id and env arguments, or a clear error."""
    try:
        record = json.loads(record_path.read_text())
        env_id, env_kwargs = record["env_id"], dict(record["env_kwargs"])
    except (json.JSONDecodeError, KeyError, TypeError) as err:
        raise ValueError(f"{record_path} is not a multilift run record: {err}") from None
    if env_id not in SYSTEM_IDS.values():
        raise ValueError(f"{record_path}: env_id {env_id!r} is not a multilift system")
    return record, env_id, env_kwargs


def _load_rllib_run(folder: Path, record_path: Path) -> PolicyRun:
    """A run of ``multilift train --backend rllib``: its checkpoint and agents' policies.

    Raises:
        RuntimeError: if Ray (RLlib) is not installed.
    """
    from multilift.evaluation.rllib_policy import load_rllib_policy

    record, env_id, env_kwargs = _read_record(record_path)
    try:
        policy_of, multi_agent = dict(record["policies"]), dict(record["multi_agent"])
    except (KeyError, TypeError) as err:
        raise ValueError(f"{record_path}: an RLlib run record needs 'policies' and "
                         f"'multi_agent' ({err})") from None
    policy = load_rllib_policy(folder / record.get("model", "model"), policy_of)
    return PolicyRun(f"policy:{folder.name}", policy, env_id, env_kwargs, None, record,
                     multi_agent)


def load_sb3_policy(path: str | Path, algorithm: str | None = None) -> Policy:
    """Load a stable-baselines3 PPO/SAC/TD3 model saved at ``path`` (needs ``[train]``)."""
    try:
        import stable_baselines3 as sb3
    except ImportError as err:  # pragma: no cover - depends on the install
        raise RuntimeError(
            "--policy needs stable-baselines3: pip install multilift[train]"
        ) from err
    names = [algorithm] if algorithm else ["PPO", "SAC", "TD3"]
    errors = []
    for name in names:
        try:
            return getattr(sb3, name).load(str(path), device="cpu")
        except Exception as err:  # noqa: BLE001 - try the next algorithm
            errors.append(f"{name}: {err}")
    raise ValueError(f"could not load a policy from {path}: " + "; ".join(errors))
