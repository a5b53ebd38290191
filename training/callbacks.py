"""The training loop's monitor: progress bar, periodic evaluation, atomic checkpoints."""

from __future__ import annotations

import json
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from tqdm import tqdm

from multilift.evaluation.results_io import atomic_write
from multilift.evaluation.run_files import checkpoint_path
from multilift.training import learning_curve


class TrainingMonitor(BaseCallback):
    """Shows progress, evaluates on held-out seeds and checkpoints, every N env steps.

    The evaluation flies the deterministic policy through the benchmark's episode loop
    (:func:`multilift.evaluation.episodes.fly_episode`) on ``cfg.eval_seeds`` and appends a
    row to ``eval.csv`` (and to TensorBoard). A checkpoint is
    ``checkpoints/model_<N>_steps.zip`` (kept, so that any one can be benched) and its
    copy ``checkpoints/latest.zip`` (plus the replay buffer of off-policy algorithms and
    ``state.json``), each written to a temporary file and renamed, so an interrupted run
    resumes from the last one whole.

    Args:
        cfg: The run's :class:`~multilift.training.sb3.TrainConfig`.
        ckpt_dir: The checkpoint folder.
        save: ``save(model, path)``, atomic.
        progress: Show a progress bar.
        total: Total env steps of the run (for the bar).
    """

    def __init__(self, cfg: Any, ckpt_dir: Path, save: Callable[[Any, Path], None],
                 progress: bool, total: int) -> None:
        super().__init__()
        self.cfg, self.ckpt_dir, self._save = cfg, ckpt_dir, save
        self.progress, self.total = progress, total
        self.bar: tqdm | None = None
        self.eval_path = ckpt_dir.parent / "eval.csv"
        state = ckpt_dir / "state.json"
        self.previous_wall_s = json.loads(state.read_text())["wall_time_s"] if state.exists() \
            else 0.0
        self._start = time.perf_counter()
        self._last_eval = self._last_ckpt = 0
        self._eval_env: Any = None
        #: The newest checkpoint written by this monitor, and its env steps.
        self.last_checkpoint: Path | None = None
        self._checkpoint_steps = -1

    def _on_training_start(self) -> None:
        done = int(self.model.num_timesteps)
        self._last_eval = self._last_ckpt = done
        if self.progress:
            self.bar = tqdm(total=self.total, initial=done, unit="step", desc="train",
                            dynamic_ncols=True, mininterval=1.0)

    def wall_s(self) -> float:
        """Training wall time so far (s), across resumes."""
        return self.previous_wall_s + time.perf_counter() - self._start

    def _on_step(self) -> bool:
        steps = int(self.model.num_timesteps)
        if self.bar is not None:
            self.bar.update(steps - self.bar.n)
            buf = self.model.ep_info_buffer
            if buf and self.n_calls % 50 == 0:
                self.bar.set_postfix(ep_return=f"{np.mean([e['r'] for e in buf]):.1f}",
                                     ep_len=f"{np.mean([e['l'] for e in buf]):.0f}")
        if steps >= self.total:  # the end evaluates and checkpoints after the last update
            return True
        if steps - self._last_eval >= self.cfg.eval_every:
            self._last_eval = steps
            self.evaluate(steps)
        if steps - self._last_ckpt >= self.cfg.checkpoint_every:
            self._last_ckpt = steps
            self.checkpoint()
        return True

    def _on_training_end(self) -> None:
        self.evaluate(int(self.model.num_timesteps))
        self.checkpoint()
        if self.bar is not None:
            self.bar.close()

    def checkpoint(self) -> None:
        """Write ``model_<N>_steps.zip`` and ``latest.zip`` (and the buffer, the wall time)."""
        steps = int(self.model.num_timesteps)
        numbered = checkpoint_path(self.ckpt_dir.parent, steps)
        self._save(self.model, numbered)
        tmp = self.ckpt_dir / "latest.partial.zip"
        shutil.copyfile(numbered, tmp)
        os.replace(tmp, self.ckpt_dir / "latest.zip")
        self.last_checkpoint, self._checkpoint_steps = numbered, steps
        if hasattr(self.model, "save_replay_buffer"):
            tmp = self.ckpt_dir / "replay_buffer.partial.pkl"
            self.model.save_replay_buffer(tmp)
            tmp.replace(self.ckpt_dir / "replay_buffer.pkl")
        atomic_write(self.ckpt_dir / "state.json", json.dumps(
            {"timesteps": int(self.model.num_timesteps), "wall_time_s": self.wall_s()}))

    def keep_on_interrupt(self) -> Path | None:
        """After Ctrl-C: checkpoint the present model (unless just done); the file kept.

        A second Ctrl-C while saving leaves the previous checkpoint whole.
        """
        if self.bar is not None:
            self.bar.close()
        if self._checkpoint_steps != int(self.model.num_timesteps):
            self.checkpoint()
        return self.last_checkpoint

    def evaluate(self, steps: int) -> dict[str, float]:
        """Fly the held-out seeds; log and append the learning curve's row."""
        import gymnasium as gym

        from multilift.evaluation.residual import residual_env

        def make_env() -> Any:
            env = gym.make(self.cfg.env_id, **self.cfg.env_kwargs)
            if self.cfg.residual is not None:
                env = residual_env(env, **self.cfg.residual.model_dump())
            return env

        policy: Any = self.model
        if getattr(self.cfg, "multi_agent", None) is not None:
            from multilift.training.multiagent import team_evaluation

            make_env, policy = team_evaluation(self.cfg, self.model)
        row = learning_curve.evaluate(make_env, policy, self.cfg.eval_seeds, steps,
                                      self.wall_s())
        learning_curve.append_row(self.eval_path, row)
        for key, value in row.items():
            self.logger.record(f"eval/{key}", value)
        if self.bar is not None:
            self.bar.write(learning_curve.describe(row, len(self.cfg.eval_seeds)))
        return row
