"""The training callbacks: the crawler's TensorBoard scalars, and torch's threads for the updates.

TensorBoard scalars, logged beside SB3's own:

``crawler/success_rate``, ``crawler/tip_over_rate``, ``crawler/progress``, ``crawler/flipper_collisions``,
``crawler/difficulty`` (the episodes' difficulty: the curriculum's level when it is on) and ``reward_terms/<term>`` (each term's per-episode sum), averaged over the episodes that ended since
SB3's last log dump (``logger.record_mean``).
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback


class CrawlerMetricsCallback(BaseCallback):
    def __init__(self, verbose: int = 0) -> None:
        super().__init__(verbose)
        self._term_sums: list[defaultdict[str, float]] = []

    def _on_training_start(self) -> None:
        self._term_sums = [defaultdict(float) for _ in range(self.training_env.num_envs)]

    def _on_step(self) -> bool:
        infos = self.locals.get("infos", [])
        dones = self.locals.get("dones", np.zeros(len(infos), dtype=bool))
        for i, (info, done) in enumerate(zip(infos, dones)):
            sums = self._term_sums[i]
            for name, value in info.get("reward_terms", {}).items():
                sums[name] += value
            if done:
                self._record_episode(info, sums)
                self._term_sums[i] = defaultdict(float)
        return True

    def _record_episode(self, info: dict, term_sums: dict[str, float]) -> None:
        log = self.logger.record_mean
        log("crawler/success_rate", float(bool(info.get("success", False))))
        log("crawler/tip_over_rate", float(info.get("termination_reason") == "tipped_over"))
        log("crawler/progress", float(info.get("progress", 0.0)))
        log("crawler/flipper_collisions", float(info.get("flipper_collisions", 0)))
        if info.get("difficulty") is not None:  # the curriculum's level, or the drawn one without it
            log("crawler/difficulty", float(info["difficulty"]))
        for name, total in term_sums.items():
            log(f"reward_terms/{name}", float(total))


class UpdateThreadsCallback(BaseCallback):
    """Torch gets ``update_threads`` threads for the gradient updates and one while collecting.

    The env workers wait while the algorithm updates (PPO after each rollout, SAC every
    ``train_freq`` steps), so the update may use their cores; while they step, a second torch thread
    only competes with them (``configure_torch``). Measured on 2 cores with 2 workers, trainings
    paused, alternating in one process (docs/training.md): PPO 1,152 against 1,069-1,107 env steps/s,
    SAC 254-282 against 210-216. With ``ppo.yml``'s 16 envs over 2 workers an update sample took
    146-201 us against 198-230 in quiet windows, and about 1,500 beside one other busy process.
    Opt-in (``crawler-gym train --update-threads``, or a config's ``callback``): two SAC trainings
    side by side on 2 cores with 2 update threads each ran at about 20 env steps/s each.
    """

    def __init__(self, update_threads: int, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.update_threads = update_threads

    def _on_rollout_end(self) -> None:  # SB3 calls it right before ``train()``
        torch.set_num_threads(self.update_threads)

    def _on_rollout_start(self) -> None:
        torch.set_num_threads(1)

    def _on_training_end(self) -> None:
        torch.set_num_threads(1)

    def _on_step(self) -> bool:
        return True
