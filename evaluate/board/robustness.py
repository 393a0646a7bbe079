"""The robustness table: each row's success under each condition of the ``robustness`` suite.

The suite runs the same test levels under every condition (:data:`~evaluate.suite_design.ROBUSTNESS_CONDITIONS`),
so a condition's effect is a *paired* difference: per level, success under the condition minus
success under the nominal one, averaged over the levels, with a percentile bootstrap over levels
(fixed seed). A record's condition is its cell's suffix (``step-up0.30-a25.sensor_noise``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from crawler_gym.evaluation.metrics import EpisodeRecord
from crawler_gym.evaluation.stats import DEFAULT_SEED, bootstrap_rng, paired_difference_interval
from evaluate.suite_design import ROBUSTNESS_CONDITIONS

CONDITIONS: tuple[str, ...] = tuple(name for name, _, _ in ROBUSTNESS_CONDITIONS)
NOMINAL = "nominal"
ROBUSTNESS_REPS = 5000


def split_cell(cell: str) -> tuple[str, str | None]:
    """(base cell, condition) of a robustness cell; (cell, None) for any other cell."""
    for condition in CONDITIONS:  # names hold dots themselves ("friction_0.6"): match whole suffixes
        if cell.endswith(f".{condition}") and len(cell) > len(condition) + 1:
            return cell[: -len(condition) - 1], condition
    return cell, None


def condition_success(records: Sequence[EpisodeRecord]) -> dict[str, dict[tuple[str, int | None, int], float]]:
    """condition -> {(base cell, level seed, run): success} for the records that carry a condition."""
    out: dict[str, dict[tuple[str, int | None, int], float]] = {}
    for r in records:
        base, condition = split_cell(r.cell)
        if condition is not None:
            out.setdefault(condition, {})[(base, r.level_seed, r.run)] = float(r.success)
    return out


def paired_effect(
    condition: Mapping[object, float],
    nominal: Mapping[object, float],
    reps: int = ROBUSTNESS_REPS,
    seed: int = DEFAULT_SEED,
) -> tuple[float, float, float] | None:
    """Mean of (condition - nominal) over the levels both ran, with its 95 % bootstrap interval."""
    levels = sorted(set(condition) & set(nominal), key=str)
    if not levels:
        return None
    condition_values, nominal_values = [condition[k] for k in levels], [nominal[k] for k in levels]
    effect = paired_difference_interval(condition_values, nominal_values, rng=bootstrap_rng(seed), reps=reps)
    return effect.estimate, effect.low, effect.high


def render_robustness(records_by_policy: Mapping[str, Sequence[EpisodeRecord]], suite: str) -> list[str]:
    """The table as Markdown lines; no lines when no record carries a condition."""
    tables = {p: condition_success(records) for p, records in records_by_policy.items()}
    if not any(tables.values()):
        return []
    shown = [c for c in CONDITIONS if any(c in t for t in tables.values())]
    lines = [
        f"### Robustness (`{suite}`)",
        "",
        "Success on the same levels under each condition; in brackets the paired difference to `nominal` "
        "in points with its 95 % bootstrap interval over levels.",
        "",
        "| policy | " + " | ".join(shown) + " |",
        "|---|" + "|".join("---" for _ in shown) + "|",
    ]
    for policy, table in tables.items():
        cells = []
        for condition in shown:
            values = table.get(condition)
            if not values:
                cells.append("-")
                continue
            text = f"{100 * np.mean(list(values.values())):.1f} %"
            effect = paired_effect(values, table.get(NOMINAL, {})) if condition != NOMINAL else None
            if effect is not None:
                text += f" ({100 * effect[0]:+.1f} [{100 * effect[1]:+.1f}, {100 * effect[2]:+.1f}])"
            cells.append(text)
        lines.append(f"| {policy} | " + " | ".join(cells) + " |")
    descriptions = "; ".join(f"`{name}`: {why}" for name, _, why in ROBUSTNESS_CONDITIONS if name in shown)
    return lines + ["", f"Conditions: {descriptions}.", ""]
