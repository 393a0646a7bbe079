"""Parameter tables of the terrain families: names, ranges, units, docs, and how difficulty maps them.

Each family declares a tuple of :class:`Param`. :func:`resolve_params` turns (difficulty, overrides,
rng) into the dict of parameters actually used, validating overrides against the table.

Difficulty (legged_gym style): a parameter with ``easy``/``hard`` ends is set to
``lerp(easy, hard, u)`` with ``u`` drawn uniformly from ``[d - DIFFICULTY_JITTER, d + DIFFICULTY_JITTER]``
clipped to [0, 1], so one difficulty gives a narrow band of levels rather than a single one (held-out
test levels at a fixed difficulty then differ from the training ones). ``difficulty=None`` draws
``u`` uniformly from [0, 1] for each scaled parameter independently. Parameters without ``easy``/
``hard`` are drawn uniformly from ``sample_range`` (or ``choices``) whatever the difficulty.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

DIFFICULTY_JITTER = 0.1


@dataclass(frozen=True)
class Param:
    """One generator parameter in physical units."""

    name: str
    unit: str
    doc: str
    kind: str = "float"  # "float" | "int" | "choice" | "dict"
    low: float | None = None
    high: float | None = None
    easy: float | None = None
    hard: float | None = None
    sample_range: tuple[float, float] | None = None
    choices: tuple[str, ...] = ()
    default: Any = None  # used when neither scaled nor sampled (e.g. dict parameters)

    def range_text(self) -> str:
        if self.kind == "choice":
            return " | ".join(repr(c) for c in self.choices)
        if self.kind == "dict":
            return "dict"
        return f"[{_fmt(self.low)}, {_fmt(self.high)}]"

    def validate(self, value: Any, family: str) -> Any:
        """Return ``value`` normalised to the parameter's type, or raise ValueError."""
        where = f"{family}.{self.name}"
        if self.kind == "choice":
            if value not in self.choices:
                raise ValueError(f"{where}={value!r} is not allowed; choose one of {list(self.choices)}")
            return value
        if self.kind == "dict":
            if not isinstance(value, Mapping):
                raise ValueError(f"{where} must be a dict, got {value!r}")
            return dict(value)
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ValueError(f"{where} must be a number in {self.range_text()} {self.unit}, got {value!r}")
        number = float(value)
        if not math.isfinite(number):
            raise ValueError(f"{where} must be finite, got {value!r}")
        if self.kind == "int":
            if number != round(number):
                raise ValueError(f"{where} must be an integer in {self.range_text()}, got {value!r}")
            number = int(round(number))
        assert self.low is not None and self.high is not None
        if not self.low - 1e-12 <= number <= self.high + 1e-12:
            raise ValueError(f"{where}={value!r} is outside the allowed range {self.range_text()} {self.unit}")
        return number

    def sample(self, rng: np.random.Generator, difficulty: float | None) -> Any:
        """Draw a value (see the module docstring for the difficulty mapping)."""
        if self.kind == "choice":
            return self.choices[int(rng.integers(len(self.choices)))]
        if self.kind == "dict":
            return dict(self.default)
        if self.easy is not None and self.hard is not None:
            if difficulty is None:
                u = float(rng.uniform(0.0, 1.0))
            else:
                lo = max(0.0, difficulty - DIFFICULTY_JITTER)
                hi = min(1.0, difficulty + DIFFICULTY_JITTER)
                u = float(rng.uniform(lo, hi))
            if self.kind == "int":
                # Integers: equal-width bins over [easy, hard] so both ends are reachable.
                n = int(abs(self.hard - self.easy)) + 1
                k = min(int(u * n), n - 1)
                step = 1 if self.hard >= self.easy else -1
                return int(self.easy) + step * k
            return float(self.easy + u * (self.hard - self.easy))
        lo_s, hi_s = self.sample_range if self.sample_range is not None else (self.low, self.high)
        assert lo_s is not None and hi_s is not None
        if self.kind == "int":
            return int(rng.integers(int(lo_s), int(hi_s) + 1))
        return float(rng.uniform(lo_s, hi_s))

    def table_row(self) -> dict[str, Any]:
        row: dict[str, Any] = {"name": self.name, "unit": self.unit, "range": self.range_text(), "doc": self.doc}
        if self.easy is not None:
            row["difficulty"] = f"{_fmt(self.easy)} (d=0) -> {_fmt(self.hard)} (d=1)"
        elif self.kind == "choice":
            row["difficulty"] = "uniform choice"
        elif self.sample_range is not None and self.sample_range[0] == self.sample_range[1]:
            row["difficulty"] = f"fixed at {_fmt(self.sample_range[0])}"
        elif self.sample_range is not None:
            row["difficulty"] = f"uniform in [{_fmt(self.sample_range[0])}, {_fmt(self.sample_range[1])}]"
        else:
            row["difficulty"] = "default" if self.kind == "dict" else "uniform over the range"
        return row


def _fmt(value: float | None) -> str:
    if value is None:
        return "-"
    return f"{value:g}"


def format_table(family: str, params: Sequence[Param]) -> str:
    """A plain-text table of a family's parameters (for docstrings and error messages)."""
    lines = [f"{family}:"]
    for p in params:
        row = p.table_row()
        lines.append(f"  {p.name} [{p.unit}] {row['range']}: {p.doc} (sampling: {row['difficulty']})")
    return "\n".join(lines)


def check_difficulty(difficulty: float | None) -> float | None:
    if difficulty is None:
        return None
    if isinstance(difficulty, bool) or not isinstance(difficulty, (int, float, np.integer, np.floating)):
        raise ValueError(f"difficulty must be a number in [0, 1] or None, got {difficulty!r}")
    d = float(difficulty)
    if not 0.0 <= d <= 1.0:
        raise ValueError(f"difficulty must be in [0, 1] or None, got {difficulty!r}")
    return d


def resolve_params(
    family: str,
    table: Sequence[Param],
    rng: np.random.Generator,
    difficulty: float | None,
    overrides: Mapping[str, Any] | None,
) -> dict[str, Any]:
    """The parameters actually used: sampled values, replaced by validated overrides.

    Every parameter is drawn (even when overridden) so that overriding one parameter leaves the
    random stream, and therefore the others, unchanged.
    """
    checked = validate_overrides(family, table, overrides)
    values: dict[str, Any] = {}
    for p in table:
        sampled = p.sample(rng, difficulty)
        values[p.name] = checked[p.name] if p.name in checked else sampled
    return values


def validate_overrides(
    family: str, table: Sequence[Param], overrides: Mapping[str, Any] | None, one_line: bool = False
) -> dict[str, Any]:
    """``overrides`` checked against ``table`` (in its order): an unknown name or a value out of its
    range raises ValueError naming it and what is allowed; returns the validated values.

    An unknown name is answered with the family's whole parameter table, or with the allowed names
    alone when ``one_line`` (a suite file's error names its entry on one line).
    """
    by_name = {p.name: p for p in table}
    overrides = dict(overrides or {})
    unknown = sorted(set(overrides) - set(by_name))
    if unknown:
        allowed = f" {list(by_name)}" if one_line else "\n" + format_table(family, table)
        raise ValueError(f"unknown {family} parameter(s) {unknown}; allowed:{allowed}")
    return {p.name: p.validate(overrides[p.name], family) for p in table if p.name in overrides}
