"""Leaderboard-style evaluation: suites of held-out levels, per-episode metrics, statistics,
results files, the leaderboard and plots.

Light to import: the simulator, SB3 and matplotlib load only inside the functions that need them.
"""

from crawler_gym.evaluation.metrics import EpisodeRecord, EpisodeRecorder, GroupSummary, aggregate
from crawler_gym.evaluation.stats import (
    Interval,
    iqm,
    iqm_interval,
    normalised_score,
    probability_of_improvement,
    probability_of_improvement_interval,
    wilson_interval,
)

__all__ = [
    "EpisodeRecord",
    "EpisodeRecorder",
    "GroupSummary",
    "Interval",
    "aggregate",
    "iqm",
    "iqm_interval",
    "normalised_score",
    "probability_of_improvement",
    "probability_of_improvement_interval",
    "wilson_interval",
]
