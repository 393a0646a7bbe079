"""The project's training workshop, run from the checkout's root: the baselines' experiment configs
(``train/experiments/*.yml``, for ``crawler-gym train --config``) and the model-card writer
(``python -m train.cards``). The library's training entry is :mod:`crawler_gym.training`."""

from pathlib import Path

EXPERIMENTS = Path(__file__).resolve().parent / "experiments"
