"""Outcomes per case (a step angle, a corridor layout, an incline, a block height) and task (a)'s
failure boundary."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from crawler_gym.evaluation.metrics import EpisodeRecord
from crawler_gym.evaluation.stats import Interval, wilson_interval
from evaluate.paper_study.suite import cases

# The terrain parameter a task's cases vary (the value a case is plotted and tabled at).
CASE_PARAMETER: Mapping[str, str] = {
    "step_approach": "approach_deg",
    "corridor_wall": "width_m",
    "slope_side": "incline_deg",
    "irregular_side_steps": "max_height_m",
}


@dataclass(frozen=True)
class CaseSummary:
    """Outcomes of one case over its seeds."""

    task: str
    case: str
    value: float
    n: int
    successes: int
    interval: Interval
    reasons: dict[str, int]
    max_roll_deg: float  # median over the seeds of the episode's largest |roll|
    contacts: tuple[int, ...]  # flipper-wall contacts per episode

    @property
    def rate(self) -> float:
        return self.successes / self.n


def case_of(record: EpisodeRecord) -> str:
    """The case id of a record (its entry id without the seed suffix)."""
    return record.entry_id.rsplit("_s", 1)[0]


def seed_index_of(record: EpisodeRecord) -> int:
    """The seed index of a record (its entry id's ``_s<k>`` suffix)."""
    return int(record.entry_id.rsplit("_s", 1)[1])


def summarize(records: Sequence[EpisodeRecord]) -> dict[str, list[CaseSummary]]:
    """Per task, per case (in the suite's order): success with a 95 % Wilson interval, end reasons,
    median largest roll, contacts."""
    suite_cases = cases()
    order = {
        stem: (task, i, terrain)
        for task, task_cases in suite_cases.items()
        for i, (stem, _, terrain) in enumerate(task_cases)
    }
    groups: dict[str, list[EpisodeRecord]] = {}
    for r in records:
        if case_of(r) not in order:
            raise ValueError(f"record {r.entry_id!r} is not an entry of the paper suite")
        groups.setdefault(case_of(r), []).append(r)
    out: dict[str, list[CaseSummary]] = {}
    for case in sorted(groups, key=lambda c: order[c][1]):
        task, _, terrain = order[case]
        rs = groups[case]
        ok = sum(r.success for r in rs)
        reasons: dict[str, int] = {}
        for r in rs:
            reasons[r.end_reason] = reasons.get(r.end_reason, 0) + 1
        out.setdefault(task, []).append(
            CaseSummary(
                task,
                case,
                float(terrain[CASE_PARAMETER[task]]),
                len(rs),
                ok,
                wilson_interval(ok, len(rs)),
                reasons,
                float(np.median([math.degrees(r.max_abs_roll_rad) for r in rs])),
                tuple(int(r.flipper_collisions) for r in rs),
            )
        )
    return out


def failure_boundary(step_cases: Sequence[CaseSummary]) -> dict[str, Any]:
    """Where the step sweep first fails: the smallest angle with any failure, the smallest with a
    majority of failures, how those failed, and the larger angles that succeed again."""
    ordered = sorted(step_cases, key=lambda c: c.value)
    first = next((c for c in ordered if c.successes < c.n), None)
    majority = next((c for c in ordered if c.rate < 0.5), None)
    recovered = [c.value for c in ordered if majority is not None and c.value > majority.value and c.rate >= 0.5]
    return {
        "first_failure_deg": None if first is None else first.value,
        "first_failure_reasons": {} if first is None else {k: v for k, v in first.reasons.items() if k != "goal"},
        "majority_failure_deg": None if majority is None else majority.value,
        "majority_failure_reasons": {}
        if majority is None
        else {k: v for k, v in majority.reasons.items() if k != "goal"},
        "recovered_above_deg": recovered,
        "last_all_success_deg": max((c.value for c in ordered if first is None or c.value < first.value), default=None),
    }


def boundary_text(b: Mapping[str, Any] | None) -> str:
    """One line on a :func:`failure_boundary` result."""
    if not b or b["first_failure_deg"] is None:
        return "no failure at 0-60 deg"
    text = f"first failure at {b['first_failure_deg']:.0f} deg ({', '.join(f'{k} {v}' for k, v in b['first_failure_reasons'].items())})"
    if b["majority_failure_deg"] is not None:
        text += f"; most seeds fail from {b['majority_failure_deg']:.0f} deg"
        if b["recovered_above_deg"]:
            text += f", but {', '.join(f'{a:.0f}' for a in b['recovered_above_deg'])} deg succeed again"
    return text


def first_failed_episode(
    step_cases: Sequence[CaseSummary], records: Sequence[EpisodeRecord]
) -> tuple[float, int] | None:
    """(angle, seed index) of the first failed episode at the smallest angle with a failure."""
    angle = failure_boundary(step_cases)["first_failure_deg"]
    if angle is None:
        return None
    for r in records:
        if r.entry_id.startswith("step_") and not r.success and float(r.terrain["approach_deg"]) == angle:
            return float(angle), seed_index_of(r)
    return None
