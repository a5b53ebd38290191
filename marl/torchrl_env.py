"""TorchRL envs of the multi-agent systems: the compiled batch as one ``EnvBase``.

:class:`TeamBatchEnv` steps :func:`multilift.envs.parallel_vec_env` (N teams in the
compiled batch, no Python per copy) as a TorchRL env of ``batch_size [N]``, with the
BenchMARL convention of one agent group ``"agents"`` (``quad_0`` ... ``quad_{n-1}``):

=====================================  ===================  =========================
key                                    shape                what
=====================================  ===================  =========================
``("agents", "observation")``          ``(N, n, d)``        local observations
``("agents", "action")``               ``(N, n, a)``        normalised actions [-1, 1]
``("agents", "reward")``               ``(N, n, 1)``        per-agent rewards
``("agents", "done"/"terminated"/``    ``(N, n, 1)``        bool, every agent of a team
``"truncated")``                                            ends with it
``"state"``                            ``(N, state_dim)``   the global state
``"done"/"terminated"/"truncated"``    ``(N, 1)``           bool, the team's
=====================================  ===================  =========================

TorchRL resets the teams it saw end through ``_reset`` with a ``"_reset"`` mask (at the
root or in the group): only those teams are reset
(:meth:`~multilift.envs.multiagent.vector.CableTeamParallelVectorEnv.reset_copies`), the
others keep flying. ``set_seed(s)`` resets team i with seed ``s + i`` at once, so that the
next full ``reset()`` starts those very episodes.

:func:`pettingzoo_env` is TorchRL's own ``PettingZooWrapper`` over
:func:`multilift.envs.parallel_env` with the same group and state keys, one team at a time.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase, PettingZooWrapper

from multilift.envs.multiagent import parallel_env, parallel_vec_env

#: The one agent group (BenchMARL's convention for a team of identical agents).
GROUP = "agents"


def _box_spec(low: np.ndarray, high: np.ndarray, shape: tuple[int, ...],
              device: Any) -> Bounded | Unbounded:
    """A float32 spec of a Box's bounds broadcast to ``shape`` (Unbounded if all infinite)."""
    if np.isinf(low).all() and np.isinf(high).all():
        return Unbounded(shape=shape, dtype=torch.float32, device=device)
    return Bounded(low=torch.from_numpy(np.broadcast_to(low, shape).astype(np.float32)),
                   high=torch.from_numpy(np.broadcast_to(high, shape).astype(np.float32)),
                   shape=shape, dtype=torch.float32, device=device)


def _flags(shape: tuple[int, ...], device: Any) -> Composite:
    """``done``, ``terminated`` and ``truncated`` bool specs of ``shape + (1,)``."""
    return Composite({key: Categorical(n=2, shape=shape + (1,), dtype=torch.bool, device=device)
                      for key in ("done", "terminated", "truncated")}, shape=shape,
                     device=device)


class TeamBatchEnv(EnvBase):
    """N teams of system ``name`` in the compiled batch, as one TorchRL env.

    Args:
        name: ``"ACTS"``, ``"FlyCrane"`` or ``"FPR"`` (a system with the compiled batch).
        num_envs: Number of teams N (the env's ``batch_size``).
        seed: If given, :meth:`set_seed` at construction.
        device: Where the tensors go (the simulation is on the CPU).
        max_cycles: Episode length in control periods (``None``: the scenario's duration).
        **env_kwargs: As :func:`multilift.envs.parallel_vec_env` (``scenario``,
            ``action_level``, ``reward_mix``, ``communication``, ...), less
            ``autoreset_mode``: TorchRL resets ended teams itself.

    Raises:
        ValueError: for a system without the batch, or ``autoreset_mode``.
    """

    def __init__(self, name: str, num_envs: int, *, seed: int | None = None,
                 device: Any = "cpu", max_cycles: int | None = None,
                 **env_kwargs: Any) -> None:
        if "autoreset_mode" in env_kwargs:
            raise ValueError("autoreset_mode: TorchRL resets ended teams through _reset; the "
                             "batch's own autoreset is not used")
        venv = parallel_vec_env(name, num_envs, max_cycles=max_cycles, **env_kwargs)
        super().__init__(batch_size=torch.Size([num_envs]), device=device)
        self.venv, self.system_name = venv, name
        self.group_map = {GROUP: list(venv.possible_agents)}
        self._make_specs()
        self._local = np.zeros((num_envs, venv.n_agents, venv.obs_dim), dtype=np.float32)
        self._seeded = False  # set_seed reset every team: the next full reset keeps them
        if seed is not None:
            self.set_seed(seed)

    def _make_specs(self) -> None:
        v, dev = self.venv, self.device
        big, agents = (v.num_envs,), (v.num_envs, v.n_agents)
        local = v.team.local
        state = v.state_space
        self.observation_spec = Composite({
            GROUP: Composite({"observation": _box_spec(local.low, local.high,
                                                       agents + (v.obs_dim,), dev)},
                             shape=agents, device=dev),
            "state": _box_spec(state.low, state.high, big + (v.state_dim,), dev),
        }, shape=big, device=dev)
        self.full_action_spec = Composite({GROUP: Composite({"action": Bounded(
            low=-1.0, high=1.0, shape=agents + (v.act_dim,), dtype=torch.float32, device=dev)},
            shape=agents, device=dev)}, shape=big, device=dev)
        self.full_reward_spec = Composite({GROUP: Composite({"reward": Unbounded(
            shape=agents + (1,), dtype=torch.float32, device=dev)}, shape=agents, device=dev)},
            shape=big, device=dev)
        done = _flags(big, dev)
        done[GROUP] = _flags(agents, dev)
        self.full_done_spec = done

    # ------------------------------------------------------------------ TorchRL hooks
    def _set_seed(self, seed: int | None) -> None:
        """Reset every team now, team i with seed ``seed + i`` (``None``: unseeded)."""
        self._local = self.venv.reset(seed=seed)[0]
        self._seeded = True

    def _reset_rows(self, tensordict: TensorDictBase | None) -> np.ndarray | None:
        """Indices of the teams that a ``_reset`` mask names; ``None`` for every team."""
        if tensordict is None:
            return None
        present = tensordict.keys(True)
        masks = [tensordict.get(key) for key in self.reset_keys if key in present]
        if not masks:
            return None
        n = self.venv.num_envs
        chosen = torch.zeros(n, dtype=torch.bool)
        for mask in masks:
            chosen |= mask.reshape(n, -1).any(-1).cpu()
        return None if bool(chosen.all()) else np.flatnonzero(chosen.numpy())

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        rows = self._reset_rows(tensordict)
        if rows is None:
            if not self._seeded:
                self._local = self.venv.reset()[0]
        elif rows.size:
            local = self._local.copy()
            local[rows] = self.venv.reset_copies(rows)
            self._local = local
        self._seeded = False
        shape = self._local.shape[:2]
        ended = np.zeros(shape, dtype=bool)
        return self._output(self._local, None, ended, ended)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get((GROUP, "action")).detach().cpu().numpy()
        local, rewards, terminated, truncated, _ = self.venv.step(action)
        self._local, self._seeded = local, False
        return self._output(local, rewards, terminated, truncated)

    def _output(self, local: np.ndarray, rewards: np.ndarray | None, terminated: np.ndarray,
                truncated: np.ndarray) -> TensorDictBase:
        """The step's (or reset's) tensordict of the batch's arrays (shared, not copied)."""
        dev = self.device
        term = torch.from_numpy(terminated).unsqueeze(-1)
        trunc = torch.from_numpy(truncated).unsqueeze(-1)
        group = {"observation": torch.from_numpy(local), "done": term | trunc,
                 "terminated": term, "truncated": trunc}
        if rewards is not None:
            group["reward"] = torch.from_numpy(rewards.astype(np.float32)).unsqueeze(-1)
        team_term, team_trunc = term.any(1), trunc.any(1)
        out = TensorDict({GROUP: TensorDict(group, batch_size=local.shape[:2]),
                          "state": torch.from_numpy(self.venv.state()),
                          "done": team_term | team_trunc, "terminated": team_term,
                          "truncated": team_trunc}, batch_size=local.shape[:1])
        return out if dev is None or torch.device(dev).type == "cpu" else out.to(dev)

    def close(self, *, raise_if_closed: bool = True) -> None:
        """Close every team's simulation."""
        if not self.is_closed:
            self.venv.close()
        super().close(raise_if_closed=raise_if_closed)


def pettingzoo_env(name: str, *, seed: int | None = None, device: Any = "cpu",
                   max_cycles: int | None = None, **env_kwargs: Any) -> PettingZooWrapper:
    """TorchRL's ``PettingZooWrapper`` over :func:`multilift.envs.parallel_env` (one team).

    The keys of :class:`TeamBatchEnv` (group ``"agents"``, ``"state"``), plus each agent's
    numeric ``info`` under ``("agents", "info")``; ``batch_size`` is ``[]`` (TorchRL's
    ``SerialEnv`` or ``ParallelEnv`` make copies).

    Args:
        name: Any system of :data:`multilift.envs.multiagent.SYSTEMS`.
        seed: If given, ``set_seed`` at construction.
        device: Where the tensors go.
        max_cycles: As :func:`multilift.envs.parallel_env`.
        **env_kwargs: As :func:`multilift.envs.parallel_env`.
    """
    env = parallel_env(name, max_cycles=max_cycles, **env_kwargs)
    return PettingZooWrapper(env, group_map={GROUP: list(env.possible_agents)},
                             return_state=True, categorical_actions=True, seed=seed,
                             device=device)
