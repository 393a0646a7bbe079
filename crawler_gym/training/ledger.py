"""A run folder that survives being cut short: its evaluations and wall time continue across resumes.

A training run on a small machine is often stopped (a session ends, a job is killed) and resumed from a
checkpoint. Two things must then continue instead of starting over:

* ``evaluations.npz``: SB3's ``EvalCallback`` writes only its own evaluations, so a resumed run would
  overwrite the curve of everything before it and could replace ``best_model.zip`` with a worse model.
  :class:`ContinuingEvalCallback` starts from the file's rows up to the checkpoint's step count.
* the wall time: ``segments.json`` lists each stretch of training (its command, first and last step,
  wall time, and the code it ran: fingerprint and commit), rewritten at every checkpoint, so a stretch that was killed still counts up to its last
  checkpoint. :func:`run_totals` sums them for ``summary.json`` and the model card.
"""

from __future__ import annotations

import json
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

SEGMENTS_FILE = "segments.json"


class ContinuingEvalCallback(EvalCallback):
    """``EvalCallback`` that continues ``<log_path>/evaluations.npz`` and its best reward on resume."""

    def _init_callback(self) -> None:
        super()._init_callback()
        history = (
            Path(f"{self.log_path}.npz") if self.log_path else None
        )  # SB3 keeps the name without the suffix np.savez adds
        if history is None or not history.exists() or self.model.num_timesteps == 0:
            return
        with np.load(history) as saved:
            keep = saved["timesteps"] <= self.model.num_timesteps  # later rows came from the lost stretch
            self.evaluations_timesteps = [int(t) for t in saved["timesteps"][keep]]
            self.evaluations_results = [list(r) for r in saved["results"][keep]]
            self.evaluations_length = [list(n) for n in saved["ep_lengths"][keep]]
        if self.evaluations_results:
            self.best_mean_reward = float(max(np.mean(r) for r in self.evaluations_results))


class SegmentLedgerCallback(BaseCallback):
    """Appends this stretch of training to ``segments.json`` and keeps it current every ``every`` steps."""

    def __init__(self, run_dir: Path, args: dict[str, Any], every: int) -> None:
        super().__init__()
        self.path = Path(run_dir) / SEGMENTS_FILE
        self.args = args
        self.every = max(int(every), 1)
        self._segments: list[dict[str, Any]] = []
        self._started = 0.0
        self._last_written = 0

    def _on_training_start(self) -> None:
        self._segments = read_segments(self.path.parent)
        self._started = time.perf_counter()
        steps = int(self.model.num_timesteps)
        # The code it trains on: a residual agent learns against the reference controller of that code
        from crawler_gym.evaluation.fingerprint import code_fingerprint
        from crawler_gym.evaluation.results import git_commit

        self._segments.append(
            {
                "started_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
                "from_steps": steps,
                "to_steps": steps,
                "wall_s": 0.0,
                "finished": False,
                "code_fingerprint": code_fingerprint(),
                "git_commit": git_commit(),
                "args": self.args,
            }
        )
        self._last_written = steps
        self._write()

    def _on_step(self) -> bool:
        if self.model.num_timesteps - self._last_written >= self.every:
            self._last_written = int(self.model.num_timesteps)
            self._write()
        return True

    def _on_training_end(self) -> None:
        self._write(finished=True)

    def _write(self, finished: bool = False) -> None:
        segment = self._segments[-1]
        segment.update(
            to_steps=int(self.model.num_timesteps),
            wall_s=round(time.perf_counter() - self._started, 1),
            finished=finished,
        )
        self.path.write_text(json.dumps(self._segments, indent=2))


def read_segments(run_dir: Path) -> list[dict[str, Any]]:
    path = Path(run_dir) / SEGMENTS_FILE
    return json.loads(path.read_text()) if path.exists() else []


def run_totals(run_dir: Path) -> dict[str, Any]:
    """The model's steps (where the last stretch ended) and the wall time and rate of all of a run's
    stretches of training; a resumed stretch's steps count from its checkpoint."""
    segments = read_segments(run_dir)
    trained = sum(s["to_steps"] - s["from_steps"] for s in segments)
    wall_s = sum(s["wall_s"] for s in segments)
    return {
        "timesteps": segments[-1]["to_steps"] if segments else 0,
        "wall_s": wall_s,
        "env_steps_per_s": trained / wall_s if wall_s > 0 else 0.0,
        "segments": len(segments),
    }
