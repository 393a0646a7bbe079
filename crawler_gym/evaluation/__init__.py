"""Leaderboard-style evaluation: suites of held-out levels, per-episode metrics, statistics,
results files, their comparison and plots.

Light to import (the CLI's ``--help`` imports it): the names below load their module, and with it
SciPy, the simulator, SB3 or matplotlib, only when first used.

Main entry points: :func:`evaluate` (run a policy on a suite), :func:`load_suite`,
:func:`load_policy`, :class:`EpisodeRecord` / :class:`EpisodeRecorder`, :func:`aggregate`,
:func:`render_comparison` (rank results files), and the statistics :func:`wilson_interval`, :func:`iqm_interval`,
:func:`probability_of_improvement`, :func:`normalised_score`.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS: dict[str, str] = {
    "evaluate": "protocol",
    "load_policy": "policies",
    "PolicyError": "policies",
    "EvaluationError": "protocol",
    "load_suite": "suites",
    "parse_suite": "suites",
    "Suite": "suites",
    "SuiteEntry": "suites",
    "SuiteError": "suites",
    "EpisodeRecord": "metrics",
    "EpisodeRecorder": "metrics",
    "GroupSummary": "metrics",
    "aggregate": "metrics",
    "render_comparison": "leaderboard",
    "read_results": "results",
    "write_results": "results",
    "Interval": "stats",
    "wilson_interval": "stats",
    "iqm": "stats",
    "iqm_interval": "stats",
    "probability_of_improvement": "stats",
    "probability_of_improvement_interval": "stats",
    "bootstrap_rng": "stats",
    "stratified_interval": "stats",
    "paired_difference_interval": "stats",
    "hierarchical_interval": "stats",
    "hierarchical_difference_interval": "stats",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'crawler_gym.evaluation' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"crawler_gym.evaluation.{module}"), name)
    globals()[name] = value
    return value
