"""One evaluation path for baselines and learned policies: ``predict(obs, ...)``.

Anything with stable-baselines3's ``predict(observation, state, episode_start,
deterministic) -> (action, state)`` can be evaluated. :class:`ControllerPolicy` gives a
classical controller that interface: it reads the env's measurement and reference (what
the real robot would have) and returns the normalised action. :class:`PolicyRun` is a
trained policy with the record of the env it was trained in (``run.json``, written by
``multilift train``; or, for a model trained elsewhere, the env id and arguments given
with ``--env-id``), so that the benchmark rebuilds exactly that env.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from multilift.controllers.base import Controller
from multilift.envs.core.observation_layout import first_difference, layout_record
from multilift.envs.core.system_spec import SYSTEM_SPECS, current_id, spec_of_id
from multilift.envs.wrappers.residual import baseline_action
from multilift.evaluation.residual import residual_env
from multilift.evaluation.run_files import (
    REQUIRED_KEYS,
    RUN_RECORD,
    model_to_fly,
    record_folder,
)

#: ``run.json``'s ``backend`` of a run trained with RLlib.
RLLIB_BACKEND = "rllib"
#: Gymnasium id of each system name of the CLI (a view of the system specs).
SYSTEM_IDS = {key: spec.gym_id for key, spec in SYSTEM_SPECS.items()}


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
        """Normalised action of the controller for the env's present measurement.

        A controller with ``notify_fault(index)`` (an informed baseline) is told first of
        each quadrotor whose failure flag is up (its motors lost,
        :attr:`multilift.envs.core.faults.FaultSchedule.lost`), as the vehicle would report.
        """
        notify = getattr(self.controller, "notify_fault", None)
        if notify is not None:
            for index in np.flatnonzero(self.env.faults.lost):
                notify(int(index))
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
        estimator: Any = self.controller  # one with an observer also has desired_wrench
        return {"wrench_estimate": np.asarray(estimate)[0],
                "desired_contact_force_n": -float(estimator.desired_wrench[2])}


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
        model_file: The model file (or RLlib folder) flown.
        trained_timesteps: The env steps it was trained for (``None`` if unknown).
    """

    name: str
    policy: Policy
    env_id: str
    env_kwargs: dict[str, Any]
    residual: dict[str, Any] | None
    record: dict[str, Any]
    multi_agent: dict[str, Any] | None = None
    model_file: str = ""
    trained_timesteps: int | None = None

    @property
    def system(self) -> str:
        """The CLI system name (``acts``, ``flycrane``, ``fpr``, ``cableteam``, ``formation``)."""
        return spec_of_id(self.env_id).key

    @property
    def scenario(self) -> str | dict[str, Any]:
        """The scenario it was trained on (the system's hover if none was named)."""
        return self.env_kwargs.get("scenario", f"{self.system}/hover")

    def make_env(self, scenario: str | dict[str, Any] | None = None,
                 fidelity: str | None = None, **extra: Any) -> gym.Env:
        """The training env (optionally on another scenario), residual wrapper included.

        Args:
            scenario: Fly this scenario instead of the training one.
            fidelity: Fly on this backend instead of the training one (the backends share
                their spaces). Off ``analytic``, the run's ``attitude_lag`` (the analytic
                surrogate of the attitude loop) is dropped: ``rigid_body`` flies the loop
                itself, ``ideal_thrust`` none.
            **extra: More env arguments (over the run's).

        Raises:
            ValueError: if the env's spaces differ from the policy's, saying what differs,
                or its observation layout from the one the run recorded (``run.json``'s
                ``observation_layout``, where present), naming the first differing entry.
        """
        kwargs = {**self.env_kwargs, **extra}
        if scenario is not None:
            kwargs["scenario"] = scenario
        if fidelity is not None:
            kwargs["fidelity"] = fidelity
            if fidelity != "analytic":
                kwargs.pop("attitude_lag", None)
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


@dataclass(frozen=True)
class PolicySource:
    """What ``multilift bench --policy`` was given: a run, or a bare model and its env.

    Attributes:
        path: A run folder, its ``model.zip``, a checkpoint inside it, or (with
            ``env_id``) a stable-baselines3 model trained outside ``multilift train``.
        checkpoint: With a run folder, the env steps of the checkpoint to fly.
        env_id: The Gymnasium id a model without ``run.json`` is flown on.
        env_kwargs: Its env arguments, as JSON text (an object).
    """

    path: str
    checkpoint: int | None = None
    env_id: str | None = None
    env_kwargs: str | None = None

    def load(self) -> PolicyRun:
        """The policy and its env (:func:`load_policy_run`)."""
        return load_policy_run(self.path, self.checkpoint, self.env_id, self.env_kwargs)


def load_policy_run(path: str | Path, checkpoint: int | None = None, env_id: str | None = None,
                    env_kwargs: str | None = None) -> PolicyRun:
    """Load a trained policy and the record of the env to fly it in.

    ``path`` is a run folder (its final model, else its newest checkpoint, or with
    ``checkpoint`` the one taken after that many env steps:
    :func:`~multilift.evaluation.run_files.model_to_fly`), a model file with ``run.json``
    beside it, or a checkpoint file inside a run folder. A run of ``multilift train
    --backend rllib`` (``"backend": "rllib"`` in ``run.json``) loads its RLlib checkpoint
    (:mod:`multilift.evaluation.rllib_policy`). A stable-baselines3 model trained
    elsewhere (no ``run.json``) is flown on ``env_id`` with ``env_kwargs`` (JSON text).

    Raises:
        ValueError: naming the missing or unreadable file, the record's missing keys, a
            checkpoint the run lacks, or a bad ``env_id`` / ``env_kwargs``.
        RuntimeError: if stable-baselines3 is not installed.
    """
    p = Path(path)
    if not p.exists():
        raise ValueError(f"--policy {str(path)!r}: no such file or folder")
    if env_id is not None or env_kwargs is not None:
        return _load_bare_model(p, checkpoint, env_id, env_kwargs)
    folder = p if p.is_dir() else record_folder(p)
    record_path = folder / RUN_RECORD
    if not record_path.is_file():
        where = f"in {p}" if p.is_dir() else f"beside {p} (nor in the run folder above it)"
        raise ValueError(f"--policy {str(path)!r}: no {RUN_RECORD} {where}; `multilift train` "
                         "writes it and it says which env to rebuild; for a model trained "
                         "elsewhere give --env-id ID [--env-kwargs JSON]")
    record, env_id, kwargs = _read_record(record_path)
    if record.get("backend") == RLLIB_BACKEND:
        if checkpoint is not None:
            raise ValueError("--checkpoint picks a stable-baselines3 checkpoint; an RLlib run "
                             f"flies its {record.get('model', 'model')}/ folder")
        return _load_rllib_run(folder, record_path)
    if p.is_dir():
        model_path = model_to_fly(folder, checkpoint)
    elif checkpoint is not None:
        raise ValueError(f"--checkpoint {checkpoint} picks a checkpoint of a run folder: give "
                         f"--policy {folder}, not a model file")
    else:
        model_path = p
    model = load_sb3_policy(model_path, record.get("algorithm"))
    policy: Policy = model
    multi_agent = record.get("multi_agent")
    if multi_agent:
        from multilift.envs.multiagent.rows import SharedTeamPolicy

        policy = SharedTeamPolicy(model)
    return PolicyRun(f"policy:{folder.name}", policy, env_id, kwargs, record.get("residual"),
                     record, multi_agent or None, str(model_path), _steps_of(model))


def _steps_of(model: Any) -> int | None:
    """The env steps a stable-baselines3 model was trained for (saved in its file)."""
    steps = getattr(model, "num_timesteps", None)
    return None if steps is None else int(steps)


def parse_env_kwargs(text: str | None) -> dict[str, Any]:
    """``--env-kwargs``: a JSON object of env arguments (``None``: none).

    Raises:
        ValueError: for text that is not JSON, or JSON that is not an object.
    """
    if text is None:
        return {}
    try:
        value = json.loads(text)
    except json.JSONDecodeError as err:
        raise ValueError(f"--env-kwargs {text!r} is not valid JSON: {err}") from None
    if not isinstance(value, dict):
        raise ValueError(f"--env-kwargs {text!r} must be a JSON object of env arguments, "
                         """e.g. '{"scenario": "acts/hover", "action_level": "velocity"}'""")
    return value


def flown_id(env_id: Any, what: str) -> str:
    """The registered id that flies a policy recorded (or named) with ``env_id``.

    A superseded id (an older version, :attr:`SystemSpec.superseded`) flies on the id that
    replaced it, with a warning naming both: the policy's observation layout is checked
    against the env's all the same (:meth:`PolicyRun.make_env`).

    Raises:
        ValueError: for an id of no system, naming ``what`` and the known ids.
    """
    try:
        current = current_id(str(env_id))
    except ValueError:
        raise ValueError(f"{what} {env_id!r} is not a multilift system id; known: "
                         f"{', '.join(SYSTEM_IDS.values())}") from None
    if current != env_id:
        warnings.warn(f"{what} {env_id} is superseded by {current} (CHANGELOG.md says what "
                      f"changed): flying {current}", UserWarning, stacklevel=3)
    return current


def _load_bare_model(p: Path, checkpoint: int | None, env_id: str | None,
                     env_kwargs: str | None) -> PolicyRun:
    """A stable-baselines3 model without ``run.json``, flown on ``env_id`` (``--env-id``).

    Builds its env once, so that bad env arguments or spaces that do not match the
    model are refused before anything flies.
    """
    if env_id is None:
        raise ValueError("--env-kwargs needs --env-id: the Gymnasium id to fly the model on")
    env_id = flown_id(env_id, "--env-id")
    kwargs = parse_env_kwargs(env_kwargs)
    if checkpoint is not None or p.is_dir():
        raise ValueError("--env-id flies one model file trained outside `multilift train`; "
                         f"{p} is a run folder or --checkpoint was given: drop --env-id")
    if (record_folder(p) / RUN_RECORD).is_file():
        raise ValueError(f"--policy {p} has a {RUN_RECORD} that names its env; drop --env-id "
                         "and --env-kwargs")
    model = load_sb3_policy(p)
    record = {"env_id": env_id, "env_kwargs": kwargs, "residual": None, "model": str(p)}
    run = PolicyRun(f"policy:{p.stem}", model, env_id, kwargs, None, record, None, str(p),
                    _steps_of(model))
    try:
        run.make_env().close()
    except (TypeError, ValueError) as err:
        raise ValueError(f"--env-id {env_id} --env-kwargs {json.dumps(kwargs)}: {err}") from None
    return run


def _read_record(record_path: Path) -> tuple[dict[str, Any], str, dict[str, Any]]:
    """The run record, its env id and env arguments, or a clear error."""
    try:
        record = json.loads(record_path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{record_path} is not a multilift run record: {err}") from None
    if not isinstance(record, dict):
        raise ValueError(f"{record_path} is not a multilift run record: not a JSON object")
    missing = [key for key in REQUIRED_KEYS if key not in record]
    if missing:
        raise ValueError(f"{record_path} lacks the run record's required keys "
                         f"{', '.join(missing)} (the format: multilift.training.run_record)")
    env_id, env_kwargs = record["env_id"], record["env_kwargs"]
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"{record_path}: env_kwargs must be an object, not {env_kwargs!r}")
    return record, flown_id(env_id, f"{record_path}: env_id"), dict(env_kwargs)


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
    model = folder / record.get("model", "model")
    policy = load_rllib_policy(model, policy_of)
    return PolicyRun(f"policy:{folder.name}", policy, env_id, env_kwargs, None, record,
                     multi_agent, str(model), record.get("trained_timesteps"))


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
