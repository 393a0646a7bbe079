"""The leaderboard's headline and cost columns: what a policy's success cost, and success with each family weighted once.

Headline: family-weighted success over every cell
-------------------------------------------------
The standard suite is a factorial grid of *cells* (the design the built-in suites were generated from):
32 step cells but 9 of random blocks, so pooling every episode would weigh a family by its cell
count. The headline is the mean over families of each family's success rate (each family once),
over every cell that all ranked rows ran.

Why every cell, and not only the cells that discriminate (where not every episode of every row had
the same outcome; benchmark v1 counted only those until the SAC row came): a cell that every row
always passes adds nothing to the difference of two rows, but leaving it out shrinks its family's
denominator, and by how much depends on the *other* rows on the board. A new row that fails cells
the others always pass brings them back and reweighs the families of every difference. Measured on
the standard suite: adding the SAC row grew the counted stairs cells from 9 to 15, moved
``residual-random`` against the reference from -11.1 [-15.4, -6.7] to -2.7 [-6.3, +0.7] points
and ``ppo`` against ``residual-random`` from +2.7 to -5.7: verdicts that a submission by someone
else must not change. Over every cell, the difference of two rows depends on those two rows alone
(a test adds a row and checks it); the cells where every row shares one outcome are still named in
the reading guide and veiled in the per-cell figure (:func:`discriminating_cells`).

Its interval is a *paired, level-stratified* bootstrap: each replicate resamples the levels of
every family with replacement, and the same drawn levels score every policy. The difference to the
reference is taken inside each replicate, so the level-to-level variation the policies share (a
hard level is hard for all) cancels, and an interval of the difference that excludes 0 says the
test levels support the ordering.

Costs: what the success cost
----------------------------
Each cost column is a mean over the row's *successful* episodes that report the cost: a failed
episode's costs stop wherever it failed (stuck at a riser after 2 m costs little per metre, or a
lot of seconds against a wall), so mixing them in measures where the failures happened, not what
the policy pays to succeed. Its flip side: a policy that fails the hard levels has its success
costs from the easy ones only; read the cost beside the success. The interval is a percentile
bootstrap resampling the levels within each family (fixed seed: regenerating gives the same
text). A row whose records do not report a cost gets ``None`` (rendered "n/a").
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields

import numpy as np

from crawler_gym.evaluation.metrics import EpisodeRecord
from crawler_gym.evaluation.stats import (
    DEFAULT_RESAMPLES,
    DEFAULT_SEED,
    Interval,
    bootstrap_rng,
    percentile_interval,
    stratified_bootstrap,
    stratified_mean,
)


@dataclass(frozen=True)
class CostColumn:
    """A cost shown on the leaderboard: the record field, its heading, and how to print it."""

    field: str
    heading: str
    scale: float  # record unit -> shown unit
    digits: int


RAD_TO_DEG = 180.0 / math.pi
COST_COLUMNS: tuple[CostColumn, ...] = (
    CostColumn("energy_j_per_m", "energy (J/m)", 1.0, 1),
    CostColumn("mean_flipper_power_w", "flipper power (W)", 1.0, 2),
    CostColumn("flipper_wall_contact_s_per_m", "wall contact (s/m)", 1.0, 3),
    CostColumn("flipper_collisions_per_m", "wall contacts (1/m)", 1.0, 3),
    CostColumn("max_abs_roll_over_terrain_rad", "max roll over terrain (deg)", RAD_TO_DEG, 1),
    CostColumn("max_abs_pitch_over_terrain_rad", "max pitch over terrain (deg)", RAD_TO_DEG, 1),
    CostColumn("rms_angular_rate_radps", "angular rate RMS (rad/s)", 1.0, 3),
    CostColumn("rms_flipper_jerk_radps3", "flipper jerk RMS (rad/s^3)", 1.0, 0),
    CostColumn("stall_time_s", "stall time (s)", 1.0, 1),
)
COST_FIELDS_SHOWN: tuple[str, ...] = tuple(c.field for c in COST_COLUMNS)


def level_key(record: EpisodeRecord) -> tuple[str, str]:
    """(family, level) naming one test level across policies: the suite entry, else difficulty and seed."""
    level = record.entry_id or f"{record.difficulty}:{record.level_seed}"
    return record.family, level


def cell_key(record: EpisodeRecord) -> tuple[str, str]:
    """(family, cell) of a record's level: its suite cell, else (records before cells) its difficulty."""
    return record.family, record.cell or f"d{record.difficulty}"


def discriminating_cells(records_by_policy: Mapping[str, Sequence[EpisodeRecord]]) -> set[tuple[str, str]]:
    """The cells where the rows' episodes do not all share one outcome (over every row and level)."""
    outcomes: dict[tuple[str, str], set[bool]] = {}
    for records in records_by_policy.values():
        for r in records:
            outcomes.setdefault(cell_key(r), set()).add(bool(r.success))
    return {cell for cell, seen in outcomes.items() if len(seen) > 1}


def success_cost(
    records: Sequence[EpisodeRecord],
    field: str,
    seed: int = DEFAULT_SEED,
    reps: int = DEFAULT_RESAMPLES,
    confidence: float = 0.95,
) -> Interval | None:
    """Mean of ``field`` over the successful episodes reporting it, with a level bootstrap within families.

    ``None`` when no successful episode reports the field (older records, a third-party env, no success).
    """
    if reps < 1:
        raise ValueError(f"reps must be >= 1, got {reps}")
    if field not in {f.name for f in fields(EpisodeRecord)}:
        raise ValueError(f"unknown cost field {field!r}; the leaderboard's costs: {list(COST_FIELDS_SHOWN)}")
    by_family: dict[str, list[float]] = {}
    for r in records:
        value = getattr(r, field, None)
        if r.success and value is not None:
            by_family.setdefault(r.family, []).append(float(value))
    if not by_family:
        return None
    families = [family for family, values in by_family.items() for _ in values]
    values = np.concatenate([np.asarray(v) for v in by_family.values()])
    # Strata draw in sorted order: the draws do not depend on the records' order.
    replicates = stratified_bootstrap(values, families, bootstrap_rng(seed), reps, weighting="rows")
    return percentile_interval(float(np.mean(values)), replicates, confidence)


def success_costs(
    records: Sequence[EpisodeRecord], seed: int = DEFAULT_SEED, reps: int = DEFAULT_RESAMPLES
) -> dict[str, Interval | None]:
    """Every shown cost of one row (:data:`COST_COLUMNS`), ``None`` where the records lack it."""
    return {c.field: success_cost(records, c.field, seed, reps) for c in COST_COLUMNS}


def family_weighted_success(records: Sequence[EpisodeRecord]) -> float:
    """Mean over families of each family's success rate: every family weighs the same."""
    if not records:
        raise ValueError("no episodes to score")
    by_family: dict[str, list[float]] = {}
    for r in records:
        by_family.setdefault(r.family, []).append(float(r.success))
    return float(np.mean([np.mean(v) for v in by_family.values()]))


@dataclass(frozen=True)
class Headline:
    """One policy's family-weighted success and its difference to the reference (paired intervals)."""

    policy: str
    success: Interval
    difference: Interval | None  # policy - reference; None without a reference
    levels: int  # levels shared by every policy in the counted cells, over all families
    cells: int = 0  # the counted cells
    cells_shown: int = 0  # every cell the policies share (the counted ones unless ``cells`` chose some)
    families: tuple[str, ...] = ()  # the families in the headline


def _level_success(records: Sequence[EpisodeRecord]) -> dict[tuple[str, str], float]:
    """Success per level, averaged over runs (training seeds) where a level was run more than once."""
    cells: dict[tuple[str, str], list[float]] = {}
    for r in records:
        cells.setdefault(level_key(r), []).append(float(r.success))
    return {k: float(np.mean(v)) for k, v in cells.items()}


def paired_headlines(
    records_by_policy: Mapping[str, Sequence[EpisodeRecord]],
    reference: str | None,
    seed: int = DEFAULT_SEED,
    reps: int = DEFAULT_RESAMPLES,
    confidence: float = 0.95,
    cells: set[tuple[str, str]] | None = None,
) -> dict[str, Headline]:
    """Family-weighted success of every policy on the levels all of them ran, paired bootstrap over levels.

    ``cells``: count only the levels of these cells (:func:`cell_key`); None, or no shared level in
    them, counts every cell. Raises when the policies share no level (nothing to compare on).
    """
    if not records_by_policy:
        return {}
    if reps < 1:
        raise ValueError(f"reps must be >= 1, got {reps}")
    if reference is not None and reference not in records_by_policy:
        raise ValueError(f"reference {reference!r} is not among the policies {sorted(records_by_policy)}")
    policies = list(records_by_policy)
    per_level = {p: _level_success(records_by_policy[p]) for p in policies}
    shared = set.intersection(*(set(levels) for levels in per_level.values()))
    if not shared:
        raise ValueError(f"policies {policies} share no test level: cannot compare them on the same levels")
    cell_of = {level_key(r): cell_key(r) for records in records_by_policy.values() for r in records}
    shown = {cell_of[level] for level in shared}
    counted = {level for level in shared if cells is None or cell_of[level] in cells}
    # No cell discriminates: every row has the same outcome on every level, so every level is counted
    # (the rows tie whatever is counted, and a rate of the whole suite says more than none).
    shared = counted or shared
    families = sorted({family for family, _ in shared})
    ordered = sorted(shared)  # by family, then level: one row a level, one column a policy
    table = np.array([[per_level[p][level] for p in policies] for level in ordered])
    strata = [family for family, _ in ordered]
    estimates = stratified_mean(table, strata)
    replicates = stratified_bootstrap(table, strata, bootstrap_rng(seed), reps).T  # the same levels for every policy
    out: dict[str, Headline] = {}
    ref_index = policies.index(reference) if reference is not None else None
    for i, policy in enumerate(policies):
        difference = None
        if ref_index is not None:
            gap = estimates[i] - estimates[ref_index]
            difference = percentile_interval(gap, replicates[i] - replicates[ref_index], confidence)
        success = percentile_interval(estimates[i], replicates[i], confidence)
        out[policy] = Headline(
            policy,
            success,
            difference,
            len(shared),
            len({cell_of[level] for level in shared}),
            len(shown),
            tuple(families),
        )
    return out


# --- rendering -------------------------------------------------------------------------------------


def format_cost(interval: Interval | None, column: CostColumn) -> str:
    """``mean [low, high]`` in the column's unit, or ``n/a`` for a cost the records lack."""
    if interval is None:
        return "n/a"
    d, k = column.digits, column.scale
    return f"{k * interval.estimate:.{d}f} [{k * interval.low:.{d}f}, {k * interval.high:.{d}f}]"


def format_share(interval: Interval, signed: bool = False, unit: str = "") -> str:
    """A share in percent (points for a difference) with its interval: ``87.7 % [85.1, 90.1]``."""
    sign = "+" if signed else ""
    return (
        f"{100 * interval.estimate:{sign}.1f}{unit} [{100 * interval.low:{sign}.1f}, {100 * interval.high:{sign}.1f}]"
    )


def headline_text(headline: Headline) -> tuple[str, str]:
    """The headline's two cells: family-weighted success (%) and the difference to the reference (points)."""
    difference = format_share(headline.difference, signed=True) if headline.difference is not None else "n/a"
    return format_share(headline.success, unit=" %"), difference


HEADLINE_NOTE = (
    "Family-weighted success: the mean of the families' success rates (each family once, whatever its "
    "number of cells), over every cell all rows ran, so that the difference of two rows depends on them alone "
    "and not on which other rows are on the board{protocol}. Its 95 % interval and that of the difference to the reference "
    "(in points) come from one paired bootstrap: each replicate resamples the levels within every family and "
    "scores every policy on the same drawn levels (fixed seed)."
)
COST_NOTE = (
    "What the success cost: each cost is the mean over the row's *successful* episodes (a failed episode's "
    "costs stop wherever it failed, so they say where it failed rather than what succeeding costs; the flip "
    "side: a row that fails the hard levels has its costs from the easier ones, so read them beside success). "
    "95 % interval: bootstrap over levels within each family (fixed seed). Energy per metre driven and mean "
    "power are the four flipper drives' mechanical work; wall contact: seconds (and separate events) of a "
    "flipper against a wall per metre driven; max roll / pitch: the episode's largest attitude beyond the "
    "terrain's own slope, mean over episodes; angular rate and flipper jerk: the episode's RMS; stall time: "
    "seconds in spells of at least 2 s without 5 cm of new progress. n/a: the row's records do not report the cost."
)


COST_REPS = 2000  # per cost and row: eight costs x every row are drawn on each regeneration


@dataclass(frozen=True)
class RankingRow:
    """A policy's headline and success costs, as the ranking tables show them."""

    policy: str
    headline: Headline
    costs: dict[str, Interval | None]
    successes: int


def ranking_rows(records_by_policy: Mapping[str, Sequence[EpisodeRecord]], reference: str | None) -> list[RankingRow]:
    """Every policy's row, best family-weighted success first (ties by name)."""
    if not records_by_policy:
        return []
    headlines = paired_headlines(records_by_policy, reference if reference in records_by_policy else None)
    rows = [
        RankingRow(p, headlines[p], success_costs(records, reps=COST_REPS), sum(r.success for r in records))
        for p, records in records_by_policy.items()
    ]
    return sorted(rows, key=lambda r: (-r.headline.success.estimate, r.policy))


def _column(field: str) -> CostColumn:
    return next(c for c in COST_COLUMNS if c.field == field)


def _table(header: Sequence[str], body: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return lines + ["| " + " | ".join(cell.replace("|", "\\|") for cell in cells) + " |" for cells in body]


def render_ranking(
    rows: Sequence[RankingRow], reference: str | None, suite: str, protocol_doc: str | None = None
) -> list[str]:
    """The headline table and the cost table of one suite, with their notes, as Markdown lines
    (``protocol_doc``: a guide to the protocol the headline note cites, e.g. the project's own)."""
    if not rows:
        return []
    versus = f"difference to `{reference}` (points) [CI]" if reference else "difference to the reference"
    energy, roll, pitch = (
        _column("energy_j_per_m"),
        _column("max_abs_roll_over_terrain_rad"),
        _column("max_abs_pitch_over_terrain_rad"),
    )
    headline_body = [
        [
            r.policy,
            *headline_text(r.headline),
            format_cost(r.costs[energy.field], energy),
            format_cost(r.costs[roll.field], roll),
            format_cost(r.costs[pitch.field], pitch),
        ]
        for r in rows
    ]
    lines = [f"### Headline: success with each family weighted once (`{suite}`)", ""]
    lines += _table(
        ["policy", "family-weighted success [CI]", versus, energy.heading, roll.heading, pitch.heading], headline_body
    )
    h = rows[0].headline
    counted = (
        f" Counted: {h.levels} levels in the {h.cells} cells every row ran"
        + (f" (families: {', '.join(h.families)})" if h.families else "")
        + "; costs as below, over every cell."
    )
    note = HEADLINE_NOTE.format(protocol=f" ({protocol_doc})" if protocol_doc else "")
    lines += ["", note + counted, ""]
    lines += [f"### What the success cost (`{suite}`)", ""]
    cost_body = [[r.policy, str(r.successes)] + [format_cost(r.costs[c.field], c) for c in COST_COLUMNS] for r in rows]
    lines += _table(["policy", "successes"] + [c.heading for c in COST_COLUMNS], cost_body)
    return lines + ["", COST_NOTE, ""]


README_COSTS: tuple[str, ...] = (
    "energy_j_per_m",
    "flipper_wall_contact_s_per_m",
    "max_abs_roll_over_terrain_rad",
    "max_abs_pitch_over_terrain_rad",
)


def readme_cells(row: RankingRow) -> list[str]:
    """The README's compact ranking cells: headline, difference, and four success costs."""
    return [*headline_text(row.headline)] + [format_cost(row.costs[f], _column(f)) for f in README_COSTS]


def readme_headings(reference: str | None) -> list[str]:
    """Headings of :func:`readme_cells`."""
    versus = f"vs `{reference}` (points)" if reference else "vs reference"
    return ["family-weighted success [CI]", versus] + [_column(f).heading for f in README_COSTS]


def reading_guide(
    rows: Sequence[RankingRow], reference: str | None, records_by_policy: Mapping[str, Sequence[EpisodeRecord]]
) -> list[str]:
    """ "How to read it": what this board's numbers show, written from them (Markdown lines)."""
    if not rows:
        return []
    out = ["### How to read it", ""]
    best = rows[0]
    out.append(
        f"- **Success.** `{best.policy}` has the highest headline, {format_share(best.headline.success, unit=' %')}."
    )
    if reference is not None:
        above = [r.policy for r in rows if r.headline.difference is not None and r.headline.difference.low > 0]
        below = [r.policy for r in rows if r.headline.difference is not None and r.headline.difference.high < 0]
        tied = [r.policy for r in rows if r.policy != reference and r.policy not in above + below]
        parts = []
        if above:
            parts.append("above the reference with the paired interval of the difference above 0: " + _names(above))
        if below:
            parts.append("below it with the interval below 0: " + _names(below))
        if tied:
            parts.append("not told apart from it on these levels (the interval holds 0): " + _names(tied))
        if parts:
            out.append(f"  Against `{reference}`: " + "; ".join(parts) + ".")
    by_name = {r.policy: r for r in rows}
    versus = by_name.get(reference) if reference is not None and best.policy != reference else None
    if versus is None and len(rows) > 1:
        versus = rows[1]
    if versus is not None:
        out.append(
            "- **Cost.** " + _cost_comparison(best, versus) + "; read the cost columns beside the success "
            "column, and the leaderboard's cost-aware score for one number."
        )
    cells = discriminating_cells(records_by_policy)
    outcomes: dict[tuple[str, str], set[bool]] = {}
    for records in records_by_policy.values():
        for r in records:
            outcomes.setdefault(cell_key(r), set()).add(bool(r.success))
    always = sum(1 for seen in outcomes.values() if seen == {True})
    never = sum(1 for seen in outcomes.values() if seen == {False})
    out.append(
        f"- **Cells.** {len(cells)} of the {len(outcomes)} cells discriminate between these rows; every row "
        f"always succeeds in {always} and never in {never}: those add nothing to any difference (pale in the per-cell figure)."
    )
    return out + [""]


def _cost_comparison(first: RankingRow, other: RankingRow) -> str:
    """What ``first``'s successes cost against ``other``'s: energy per metre and roll beyond the terrain."""
    parts = []
    energy, roll = first.costs.get("energy_j_per_m"), first.costs.get("max_abs_roll_over_terrain_rad")
    energy_o, roll_o = other.costs.get("energy_j_per_m"), other.costs.get("max_abs_roll_over_terrain_rad")
    if energy is not None and energy_o is not None:
        ratio = f" ({energy.estimate / energy_o.estimate:.1f} x)" if energy_o.estimate > 0 else ""
        parts.append(f"{energy.estimate:.1f} J of flipper work per metre against {energy_o.estimate:.1f}{ratio}")
    if roll is not None and roll_o is not None:
        parts.append(
            f"{RAD_TO_DEG * roll.estimate:.1f} deg of largest roll beyond the terrain against {RAD_TO_DEG * roll_o.estimate:.1f}"
        )
    if not parts:
        return f"the records of `{first.policy}` or `{other.policy}` carry no costs"
    return f"`{first.policy}`'s successes cost " + " and ".join(parts) + f" for `{other.policy}`'s"


def _names(policies: Sequence[str]) -> str:
    return ", ".join(f"`{p}`" for p in policies)
