"""A trained policy as ONNX (``multilift export RUN --onnx FILE``; the ``[export]`` extra).

The file holds the deterministic policy, observation -> action, as
stable-baselines3's ``model.predict(obs, deterministic=True)`` computes it: the
observation preprocessing of the policy (float32, flattened), the actor network, the
Gaussian's mean (the deterministic action), then the clipping to the action space that
``predict`` applies (or, for a policy with ``squash_output``, its rescaling). No
observation normalisation is involved: ``multilift train`` feeds the env's observation,
already scaled to order one by the task's observation layout, unchanged.

- Input ``observation``: float32 ``(batch, D)``; output ``action``: float32
  ``(batch, A)``, normalised to [-1, 1] as the env's action space.
- A residual run's action is the residual only: the env flies
  ``clip(a_baseline + scale * action, -1, 1)``, the baseline controller acting every
  control period and the policy every ``policy_repeat`` periods; the ONNX metadata
  (``multilift.baseline``) and the command's output name that baseline.
- A multi-agent run (one policy shared by the quadrotors) exports the per-agent policy:
  input one agent's row (its local observation, then its one-hot if the run used
  ``agent_id``), output that agent's action; the team's action joins the agents' in agent
  order. A centralized critic's global-state columns, which the actor masks to zero, are
  not inputs: a quadrotor needs only what it observes itself.

The graph comes from ``torch.onnx.export(..., dynamo=True)``, the ``torch.export``-based
exporter (the TorchScript one is deprecated in torch 2.13), with a dynamic batch size.
"""

from __future__ import annotations

import json
import logging
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from stable_baselines3.common.policies import BaseModel

from multilift.evaluation.policies import RLLIB_BACKEND, PolicyRun, load_policy_run
from multilift.evaluation.run_files import RUN_RECORD, record_folder

#: ONNX opset of the exported graph (onnxruntime 1.30 runs up to 23).
OPSET = 18
#: Names of the graph's input and output.
INPUT, OUTPUT = "observation", "action"


@dataclass(frozen=True)
class OnnxExport:
    """What :func:`export_onnx` wrote.

    Attributes:
        path: The ONNX file.
        input_size: Entries of one observation row (D).
        output_size: Entries of one action (A).
        metadata: The file's ``metadata_props`` (key -> text).
    """

    path: Path
    input_size: int
    output_size: int
    metadata: dict[str, str]


def export_onnx(run: str | Path, onnx_path: str | Path) -> OnnxExport:
    """Write the deterministic policy of a stable-baselines3 run as ONNX (module docstring).

    Args:
        run: A run folder (its final model, else its newest checkpoint), or a model or
            checkpoint file with the run's ``run.json`` (as ``multilift bench --policy``).
        onnx_path: The file to write (its folder is created).

    Returns:
        The file, its input and output widths and its metadata.

    Raises:
        ValueError: for an RLlib run, or a policy other than stable-baselines3's
            actor-critic (PPO, A2C) on a continuous (Box) action space and a flat Box
            observation.
        RuntimeError: if the ``[export]`` extra (onnx, onnxscript) is not installed.
    """
    try:
        import onnx
        import onnxscript  # noqa: F401 - torch.onnx's dynamo exporter needs it
    except ImportError as err:
        raise RuntimeError(f"multilift export needs the [export] extra ({err.name} is "
                           "missing): pip install multilift[export]") from None
    _refuse_rllib(Path(run))
    policy_run = load_policy_run(run)
    model = sb3_model(policy_run)
    actor = DeterministicActor(model).eval()
    path = Path(onnx_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    example = torch.zeros(1, actor.input_size, dtype=torch.float32)
    log = logging.getLogger("torch.onnx")
    level = log.level
    log.setLevel(logging.ERROR)  # its notices of torchvision's ops, which no policy uses
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)  # torch.export's own deprecations
            torch.onnx.export(actor, (example,), str(path), input_names=[INPUT],
                              output_names=[OUTPUT], opset_version=OPSET, dynamo=True,
                              dynamic_shapes={"observation": {0: torch.export.Dim("batch")}},
                              external_data=False, verbose=False)
    finally:
        log.setLevel(level)
    proto = onnx.load(str(path))
    metadata = export_metadata(policy_run, actor.input_size)
    for key, value in metadata.items():
        entry = proto.metadata_props.add()
        entry.key, entry.value = key, value
    proto.doc_string = metadata["multilift.about"]
    onnx.save(proto, str(path))
    return OnnxExport(path, actor.input_size, actor.output_size, metadata)


def _refuse_rllib(run: Path) -> None:
    """Refuse an RLlib run (``"backend": "rllib"`` in its ``run.json``) before loading it."""
    record = (run if run.is_dir() else record_folder(run)) / RUN_RECORD
    try:
        backend = json.loads(record.read_text()).get("backend")
    except (OSError, ValueError, AttributeError):
        return  # no readable record: load_policy_run says what is wrong
    if backend == RLLIB_BACKEND:
        raise ValueError(f"{run}: an RLlib run; multilift export writes stable-baselines3 runs")


def sb3_model(policy_run: PolicyRun) -> Any:
    """The stable-baselines3 model of a run (a shared policy's per-agent model)."""
    policy: Any = policy_run.policy  # a SharedTeamPolicy holds the model as .policy
    return policy.policy if policy_run.multi_agent else policy


class DeterministicActor(torch.nn.Module):
    """``model.predict(obs, deterministic=True)`` as a torch module (module docstring).

    Args:
        model: A stable-baselines3 PPO or A2C model with a Box action space.

    Attributes:
        input_size: The observation columns it reads (a centralized critic's state
            columns, masked out of the actor, are not read).
        output_size: The action's entries.

    Raises:
        ValueError: for another policy, action or observation space.
    """

    low: torch.Tensor
    high: torch.Tensor

    def __init__(self, model: Any) -> None:
        import gymnasium as gym
        from stable_baselines3.common.distributions import (
            DiagGaussianDistribution,
            StateDependentNoiseDistribution,
        )
        from stable_baselines3.common.policies import ActorCriticPolicy

        super().__init__()
        policy, space = model.policy, model.action_space
        if not isinstance(policy, ActorCriticPolicy) or not isinstance(space, gym.spaces.Box):
            raise ValueError(f"multilift export writes PPO/A2C policies on a Box action space, "
                             f"not {type(policy).__name__} on {space}")
        dist = policy.action_dist
        if not isinstance(dist, (DiagGaussianDistribution, StateDependentNoiseDistribution)):
            raise ValueError(f"multilift export: action distribution {type(dist).__name__} "
                             "is not a Gaussian")
        obs_space = policy.observation_space
        if not isinstance(obs_space, gym.spaces.Box) or len(obs_space.shape) != 1:
            raise ValueError(f"multilift export writes policies on a flat Box observation, "
                             f"not {obs_space}")
        self.policy = policy.eval()
        self.full_size = int(obs_space.shape[0])
        self.input_size = int(getattr(policy, "actor_columns", self.full_size))
        self.output_size = int(space.shape[0])
        # The mode of a Gaussian is its mean; a gSDE bijector squashes it with tanh.
        self.tanh = bool(getattr(dist, "bijector", None) is not None)
        self.squash = bool(policy.squash_output)
        self.register_buffer("low", torch.as_tensor(space.low, dtype=torch.float32))
        self.register_buffer("high", torch.as_tensor(space.high, dtype=torch.float32))

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        """Actions (batch, A) of observations (batch, ``input_size``)."""
        if self.input_size < self.full_size:  # the masked state columns: zeros
            pad = observation.new_zeros(observation.shape[0], self.full_size - self.input_size)
            observation = torch.cat([observation, pad], dim=1)
        # The actor's features, as get_distribution takes them (BaseModel's method: the
        # actor-critic's own returns both networks' features when they are not shared).
        features = BaseModel.extract_features(self.policy, observation,
                                              self.policy.pi_features_extractor)
        mean = self.policy.action_net(self.policy.mlp_extractor.forward_actor(features))
        action = torch.tanh(mean) if self.tanh else mean
        if self.squash:  # stable-baselines3's unscale_action of a [-1, 1] output
            return self.low + 0.5 * (action + 1.0) * (self.high - self.low)
        return torch.minimum(torch.maximum(action, self.low), self.high)


def baseline_note(policy_run: PolicyRun) -> str | None:
    """What a residual run's exported action needs beside it (``None``: not residual)."""
    residual = policy_run.residual
    if not residual:
        return None
    gains = residual.get("gains")
    return (f"residual policy: the env's action is clip(a_baseline + {residual['scale']:g} "
            f"* action, -1, 1); a_baseline is the normalised command of the "
            f"{residual['controller']!r} controller "
            f"({'default gains' if not gains else f'gains {json.dumps(gains)}'}) at the "
            f"{policy_run.env_kwargs.get('action_level', 'default')!r} action level, every "
            f"control period; the policy acts every {residual.get('policy_repeat', 1)} "
            "periods and its action is held in between")


def export_metadata(policy_run: PolicyRun, input_size: int) -> dict[str, str]:
    """The ONNX file's ``metadata_props``: what flies it, and in which env.

    Keys ``multilift.*``: ``about`` (one sentence), ``run``, ``model_file``,
    ``algorithm``, ``env_id``, ``env_kwargs`` (JSON), ``trained_timesteps``,
    ``git`` (the training revision), ``residual`` (JSON or ``null``), ``baseline``
    (residual runs: :func:`baseline_note`), ``multi_agent`` (JSON or ``null``; per-agent
    input and output), ``observation_layout`` (JSON, where the run recorded it).
    """
    record, multi = policy_run.record, policy_run.multi_agent
    about = (f"deterministic policy of {policy_run.name} on {policy_run.env_id}: "
             f"{INPUT} float32 (batch, {input_size}) -> {OUTPUT} float32, normalised to "
             "[-1, 1]")
    if multi:
        about += ("; per agent: one quadrotor's row (its local observation"
                  f"{', then its one-hot index' if multi.get('agent_id') else ''}) -> its "
                  "action; the team's action joins the agents' in agent order")
    meta = {
        "about": about,
        "run": policy_run.name.removeprefix("policy:"),
        "model_file": Path(policy_run.model_file).name,
        "algorithm": str(record.get("algorithm")),
        "env_id": policy_run.env_id,
        "env_kwargs": json.dumps(policy_run.env_kwargs, sort_keys=True),
        "trained_timesteps": str(policy_run.trained_timesteps),
        "git": str(record.get("git")),
        "residual": json.dumps(policy_run.residual),
        "multi_agent": json.dumps(multi),
    }
    note = baseline_note(policy_run)
    if note is not None:
        meta["baseline"] = note
    if "observation_layout" in record:
        meta["observation_layout"] = json.dumps(record["observation_layout"])
    return {f"multilift.{key}": value for key, value in meta.items()}
