"""One run of the benchmark: make a system's env, fly a baseline or a trained policy in it.

The episode loop that every evaluation shares (the bench, its workers and Ray tasks, the
limit experiments, training's evaluation callback): :func:`fly_episode` records every
control period of one deterministic episode, :func:`run_episode` flies a baseline,
:func:`run_policy_episode` a trained policy in the env it was trained in, and
:func:`fly_job` one planned run of the bench. Each result says how it was flown
(:func:`flown_in`: env id, fidelity, action level, control rate), read from its env.
"""

from __future__ import annotations

import json
from typing import Any

import gymnasium as gym
import numpy as np

from multilift.controllers.registry import get_controller_spec
from multilift.envs.core.system_spec import SYSTEM_SPECS, get_spec
from multilift.envs.wrappers.residual import ResidualWrapper
from multilift.evaluation.formation_metrics import FormationRecorder
from multilift.evaluation.metrics import RunRecorder
from multilift.evaluation.policies import ControllerPolicy, Policy, PolicyRun
from multilift.evaluation.results_io import EpisodeResult, json_default

#: Analyses the runner asks each system's env for (they cost time, so envs skip them):
#: those its capabilities allow (:meth:`SystemSpec.diagnostics`).
DIAGNOSTICS: dict[str, dict[str, Any]] = {
    key: spec.diagnostics() for key, spec in SYSTEM_SPECS.items()}
#: The analyses the analytic backend cannot give (it has no MuJoCo accelerations).
MUJOCO_ONLY_DIAGNOSTICS = ("compute_hinf",)


def diagnostics(system: str, fidelity: str | None = None) -> dict[str, Any]:
    """The analyses of :data:`DIAGNOSTICS` that ``system``'s env computes at ``fidelity``.

    Args:
        system: A system of the CLI.
        fidelity: The backend flown (``None``: the env's default, a MuJoCo one).
    """
    out = dict(DIAGNOSTICS.get(system, {}))
    if fidelity == "analytic":
        for name in MUJOCO_ONLY_DIAGNOSTICS:
            out.pop(name, None)
    return out


def flown_in(env: gym.Env) -> dict[str, Any]:
    """How a run is flown, read from its env: what every results row records.

    Returns:
        ``env_id`` (the Gymnasium id with its version, ``multilift/ACTS-v1``),
        ``fidelity``, ``action_level`` (the env's, under any residual wrapper) and
        ``control_rate_hz`` (Hz, one over the env's control period).
    """
    u: Any = env.unwrapped  # a TeamEnv or the BearingFormationEnv (no common base)
    spec = u.spec if u.spec is not None else env.spec
    return {"env_id": None if spec is None else spec.id, "fidelity": u.fidelity,
            "action_level": u.action_level, "control_rate_hz": round(1.0 / u.dt, 9)}


def make_env(system: str, scenario: str | dict[str, Any], action_level: str,
             **kwargs: Any) -> gym.Env:
    """Make the env of ``system`` for a scenario at an action level."""
    return gym.make(get_spec(system).gym_id, scenario=scenario, action_level=action_level,
                    **kwargs)


def fly_episode(env: gym.Env, policy: Policy, seed: int,
                frames: list[np.ndarray] | None = None) -> RunRecorder:
    """Fly one episode of ``policy`` (deterministic) in ``env`` and record every period.

    A residual wrapper's periods are recorded one by one, also when its policy repeats.
    """
    u: Any = env.unwrapped  # a TeamEnv or the BearingFormationEnv (no common base)
    rec: Any
    if not get_spec(u.system).capabilities.has_load:  # a formation's bearings
        rec = FormationRecorder.for_env(u)
    else:
        rec = RunRecorder(angle_mask=u.angle_mask, rigid_load=u.truth.d == 6,
                          coordinate_names=u.coordinate_names)
    per_period = isinstance(env, ResidualWrapper)
    if isinstance(env, ResidualWrapper):  # (per_period, narrowed for the type checker)
        env.on_period = rec.record
    obs, _ = env.reset(seed=seed)
    frame_every = max(1, int(round(1.0 / (30.0 * u.dt))))
    step = 0
    while True:
        action, _ = policy.predict(obs, deterministic=True)
        extra = policy.diagnostics() if hasattr(policy, "diagnostics") else {}
        obs, _, terminated, truncated, info = env.step(action)
        if not per_period:
            rec.record(env, {**info, **extra} if extra else info)
        if frames is not None and step % frame_every == 0:
            frame = env.render()
            assert isinstance(frame, np.ndarray)  # frames come with render_mode="rgb_array"
            frames.append(frame)
        step += 1
        if terminated:
            rec.mark_crash(info["time"], info.get("termination"))
        if terminated or truncated:
            break
    env.close()
    return rec


def run_episode(
    system: str,
    controller: str,
    scenario: str | dict[str, Any],
    seed: int,
    env_kwargs: dict[str, Any] | None = None,
    frames: list[np.ndarray] | None = None,
    fidelity: str | None = None,
) -> EpisodeResult:
    """Fly one episode of the baseline ``controller`` and measure it.

    Args:
        system: A system of the CLI: ``acts``, ``flycrane``, ``fpr``, ``cableteam`` or
            ``formation``.
        controller: A registered baseline.
        scenario: Scenario name or dict.
        seed: Episode seed.
        env_kwargs: Extra env arguments.
        frames: If given, rendered frames (rgb) are appended at about 30 fps.
        fidelity: The backend to fly (``None``: the env's default).
    """
    spec = get_controller_spec(controller)
    kwargs = {**diagnostics(system, fidelity), **(env_kwargs or {})}
    if fidelity is not None:
        kwargs["fidelity"] = fidelity
    if frames is not None:
        kwargs["render_mode"] = "rgb_array"
    env = make_env(system, scenario, spec.action_level, **kwargs)
    u: Any = env.unwrapped  # as in fly_episode
    gains = u.scenario.controller_gains.get(controller)
    policy = ControllerPolicy(spec.build(u.nominal_config(), gains), env)
    policy.reset()
    name, flown = u.scenario.name, flown_in(env)
    rec = fly_episode(env, policy, seed, frames)
    return EpisodeResult(system, controller, name, seed, rec.metrics(), rec, flown)


def run_policy_episode(run: PolicyRun, scenario: str | dict[str, Any] | None, seed: int,
                       frames: list[np.ndarray] | None = None,
                       fidelity: str | None = None) -> EpisodeResult:
    """Fly one episode of a trained policy in the env it was trained in.

    Args:
        run: The policy and its run record.
        scenario: Scenario to fly (``None``: the one it was trained on).
        seed: Episode seed.
        frames: As :func:`run_episode`.
        fidelity: Fly it on this backend instead of its training one
            (:meth:`~multilift.evaluation.policies.PolicyRun.make_env`).
    """
    extra = diagnostics(run.system, fidelity or run.env_kwargs.get("fidelity"))
    if frames is not None:
        extra["render_mode"] = "rgb_array"
    env = run.make_env(scenario, fidelity=fidelity, **extra)
    u: Any = env.unwrapped  # as in fly_episode
    name, flown = u.scenario.name, flown_in(env)
    rec = fly_episode(env, run.policy, seed, frames)
    return EpisodeResult(run.system, run.name, name, seed, rec.metrics(), rec, flown)


#: One benchmark run: (system, baseline or None for the policy, scenario, seed, fidelity
#: or None for the env's own: the baseline's default, the policy's training backend).
Job = tuple[str, str | None, str | dict[str, Any], int, str | None]


def fly_job(job: Job, run: PolicyRun | None, video: bool
            ) -> tuple[EpisodeResult, list[np.ndarray] | None]:
    """Fly one run of the benchmark and measure it (here, or inside a Ray task).

    Args:
        job: (system, controller, scenario, seed, fidelity); controller ``None`` flies
            ``run``.
        run: The trained policy of the bench, if any.
        video: Also return its rendered frames.

    Returns:
        The result (metrics as plain JSON values) and the frames (``None`` without video).
    """
    system, ctrl, scen, seed, fidelity = job
    frames: list[np.ndarray] | None = [] if video else None
    if ctrl is None:
        if run is None:
            raise ValueError("a policy run needs the policy (--policy)")
        res = run_policy_episode(run, scen, seed, frames=frames, fidelity=fidelity)
    else:
        res = run_episode(system, ctrl, scen, seed, frames=frames, fidelity=fidelity)
    res.metrics = json.loads(json.dumps(res.metrics, default=json_default))
    return res, frames
