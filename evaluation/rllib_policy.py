"""A team policy trained with RLlib, behind the benchmark's ``predict``.

``multilift train --backend rllib`` saves an RLlib checkpoint whose multi-module holds one
module per policy (``shared``, or one per quadrotor), and records which policy flies
which agent in ``run.json``. :class:`RLlibTeamPolicy` flies the agents' rows (one local
observation per agent, :class:`~multilift.envs.multiagent.rows.TeamRowsWrapper`) through
their modules and joins the actions into the team's action, so ``multilift bench
--policy`` evaluates it beside the baselines. Needs ``multilift[distributed]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: Where the policies' modules lie inside an RLlib algorithm checkpoint.
MODULES_IN_CHECKPOINT = Path("learner_group") / "learner" / "rl_module"


class RLlibTeamPolicy:
    """RLlib modules flying a team, one row per agent (deterministic: the mean action).

    Args:
        modules: The RLlib ``RLModule`` of each policy id.
        policy_of: The policy id of each agent, in agent order.
    """

    def __init__(self, modules: Mapping[str, Any], policy_of: Mapping[str, str]) -> None:
        self.modules = dict(modules)
        self.agents = list(policy_of)
        self.policy_of = dict(policy_of)
        unknown = sorted(set(self.policy_of.values()) - set(self.modules))
        if unknown:
            raise ValueError(f"the run maps agents to policies {unknown} that its checkpoint "
                             f"lacks (it has {sorted(self.modules)})")
        first = self.modules[self.policy_of[self.agents[0]]]
        #: One agent's observation and action spaces (what each module was trained on).
        self.observation_space = first.observation_space
        self.action_space = first.action_space

    def actions(self, rows: NDArray[np.float32]) -> NDArray[np.float32]:
        """Each agent's action (n, width) for its row of ``rows`` (n, D)."""
        import torch

        rows = np.asarray(rows, dtype=np.float32)
        out = np.empty((len(self.agents),) + self.action_space.shape, dtype=np.float32)
        for pid in dict.fromkeys(self.policy_of.values()):
            idx = [i for i, a in enumerate(self.agents) if self.policy_of[a] == pid]
            module = self.modules[pid]
            with torch.no_grad():
                logits = module.forward_inference({"obs": torch.from_numpy(rows[idx])})
                dist = module.get_inference_action_dist_cls().from_logits(
                    logits["action_dist_inputs"])
                out[idx] = dist.to_deterministic().sample().numpy()
        return np.clip(out, self.action_space.low, self.action_space.high)

    def predict(self, observation: NDArray[np.float32], state: Any = None,
                episode_start: Any = None,
                deterministic: bool = True) -> tuple[NDArray[np.float32], Any]:
        """The team's joint action (n * width,) for rows (n, D); always deterministic."""
        return self.actions(observation).reshape(-1), state


def load_rllib_policy(checkpoint: str | Path, policy_of: Mapping[str, str]) -> RLlibTeamPolicy:
    """Load the modules of an RLlib algorithm checkpoint (no Ray instance is started).

    Raises:
        ValueError: naming the checkpoint if it holds no modules or cannot be read.
        RuntimeError: if Ray (RLlib) is not installed.
    """
    from multilift.evaluation.ray_session import import_ray

    import_ray(rllib=True)
    from ray.rllib.core.rl_module.rl_module import RLModule

    path = (Path(checkpoint) / MODULES_IN_CHECKPOINT).resolve()  # RLlib takes URIs
    if not path.is_dir():
        raise ValueError(f"{checkpoint} is not an RLlib algorithm checkpoint (no {path})")
    try:
        multi = RLModule.from_checkpoint(str(path))
    except Exception as err:  # noqa: BLE001 - any damage: say which checkpoint
        raise ValueError(f"RLlib checkpoint {checkpoint} is unreadable: {err}") from None
    return RLlibTeamPolicy({pid: multi[pid] for pid in multi.keys()}, policy_of)
