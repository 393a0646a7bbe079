"""The leaderboard of results files (their format and checks: :mod:`crawler_gym.evaluation.results`).

Only complete results files are ranked: a *partial* one (it misses entries of its suite for one of
its seeds) is listed under the table with what it lacks, and is never the reference.

Scoring (the leaderboard's columns)
-----------------------------------
* **success [CI]**: all episodes of the suite pooled, Wilson 95 % interval.
* **normalised score [CI]**: tasks are the suite's cells ((family, difficulty bucket) for records
  without cells), all of them, as the headline counts (:mod:`crawler_gym.evaluation.ranking`). The score is
  the policy's mean success rate over the (runs x tasks) matrix divided by the reference's
  (``geometric``) mean over the same tasks: 1 = reaches the goal as often as the reference, 0 =
  never. The 95 % interval is rliable's stratified bootstrap over runs when a policy has >= 2 runs
  (training seeds); with one run it resamples the test levels within each (run, task) cell instead
  (marked "levels"). The reference's rates are held fixed.

  Why not the Atari convention (random = 0, reference = 1): it needs the reference to beat random
  on every task, and here random flipper motion beats the paper's controller on many (it frees a
  robot resting on an edge). Where it does, (p - random) / (reference - random) has a negative
  denominator and a policy that succeeds *more* scores *lower*: the first leaderboard ranked
  ``fixed`` (59 % success) above the reference (69 %) that way. Why not the IQM of per-task
  ratios: a third of the tasks (every slope, the easiest steps and stairs) sit at 100 % for every
  policy, so the middle half of the ratios is 1.00 for most rows (measured: residual PPO 1.00
  [1.00, 1.00]). Success rates share one scale, so their plain mean needs no per-task rescaling
  and stays monotone and bounded.
* **progress**: mean course progress; **tip-overs**: share of episodes ended by tipping over;
  **flipper collisions**: mean flipper-wall contacts an episode.

Under the table: the headline (success with each family weighted once, paired level bootstrap, the
difference to the reference) and what the success cost (:mod:`crawler_gym.evaluation.ranking`).
:func:`render_comparison` ranks any results files this way (``crawler-gym leaderboard FILE...``);
the project's published board builds on it with its figures, cost-aware score and robustness table.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from crawler_gym.contract import POLICY_NAMES
from crawler_gym.evaluation import ranking
from crawler_gym.evaluation.metrics import DEFAULT_BUCKET_EDGES, EpisodeRecord, difficulty_bucket

# The results file's API, kept importable from here where it lived first.
from crawler_gym.evaluation.results import (  # noqa: F401
    KINDS,
    RESULTS_FORMAT,
    Coverage,
    Results,
    ResultsError,
    git_commit,
    load_results_dir,
    make_metadata,
    read_results,
    results_path,
    safe_name,
    write_results,
)
from crawler_gym.evaluation.stats import (
    DEFAULT_SEED,
    Interval,
    bootstrap_rng,
    mean_interval,
    percentile_interval,
    probability_of_improvement,
    stratum_replicates,
    wilson_interval,
)

REFERENCE_POLICY = "geometric"
DEFAULT_REPS = 20_000


def default_kind(policy_spec: str) -> str:
    """``reference`` for geometric, ``baseline`` for the other contract names, else ``agent``."""
    if policy_spec == REFERENCE_POLICY:
        return "reference"
    if policy_spec in POLICY_NAMES:
        return "baseline"
    return "agent"


# --- scoring ---------------------------------------------------------------------------------------

Task = tuple[str, str]  # (family, suite cell), or (family, difficulty bucket) for records without cells


def task_of(record: EpisodeRecord, edges: Sequence[float]) -> Task:
    """The task a record scores: its suite cell, else (records before cells) its difficulty bucket."""
    return (record.family, record.cell) if record.cell else (record.family, difficulty_bucket(record.difficulty, edges))


def _task_outcomes(records: Iterable[EpisodeRecord], edges: Sequence[float]) -> dict[int, dict[Task, np.ndarray]]:
    """Per run, per task: the successes (0/1) of its episodes."""
    cells: dict[int, dict[Task, list[float]]] = {}
    for r in records:
        task = task_of(r, edges)
        cells.setdefault(r.run, {}).setdefault(task, []).append(float(r.success))
    return {run: {t: np.asarray(v) for t, v in tasks.items()} for run, tasks in cells.items()}


def task_success_rates(
    records: Iterable[EpisodeRecord], edges: Sequence[float] = DEFAULT_BUCKET_EDGES
) -> dict[Task, float]:
    """Success rate per task, averaged over runs (each run weighs the same)."""
    per_run = _task_outcomes(records, edges)
    tasks = sorted({t for cells in per_run.values() for t in cells})
    return {t: float(np.mean([cells[t].mean() for cells in per_run.values() if t in cells])) for t in tasks}


@dataclass(frozen=True)
class NormalisedScores:
    """The (runs x tasks) matrix of normalised success rates and how it was built."""

    matrix: np.ndarray
    runs: tuple[int, ...]
    tasks: tuple[Task, ...]
    outcomes: dict[int, dict[Task, np.ndarray]]
    reference_mean: float  # the reference's mean success rate over ``tasks``


def normalised_scores(
    records: Sequence[EpisodeRecord],
    reference_rates: Mapping[Task, float],
    edges: Sequence[float] = DEFAULT_BUCKET_EDGES,
) -> NormalisedScores:
    """Success rate per run and task divided by the reference's mean over the tasks both were run on.

    The matrix's mean is the normalised score. Empty when the reference never succeeds there.
    """
    outcomes = _task_outcomes(records, edges)
    runs = tuple(sorted(outcomes))
    shared = set.intersection(*(set(c) for c in outcomes.values())) if outcomes else set()
    tasks = tuple(sorted(shared & set(reference_rates)))
    reference_mean = float(np.mean([reference_rates[t] for t in tasks])) if tasks else 0.0
    if reference_mean <= 0.0:
        return NormalisedScores(np.zeros((len(runs), 0)), runs, (), outcomes, reference_mean)
    matrix = np.array(
        [[outcomes[run][t].mean() / reference_mean for t in tasks] for run in runs], dtype=np.float64
    ).reshape(len(runs), len(tasks))
    return NormalisedScores(matrix, runs, tasks, outcomes, reference_mean)


def level_bootstrap_interval(
    scores: NormalisedScores, rng: np.random.Generator, reps: int = DEFAULT_REPS, confidence: float = 0.95
) -> Interval:
    """Score interval resampling the levels (episodes) within each (run, task) cell.

    For a policy with a single run: the uncertainty that comes from the finite set of test levels,
    with the reference's rates held at their full-sample values.
    """
    if scores.matrix.size == 0:
        raise ValueError("no tasks to score")
    cells = [(run, task) for run in scores.runs for task in scores.tasks]  # a stratum each
    outcomes = np.concatenate([scores.outcomes[run][task] for run, task in cells])
    strata = [cell for cell in cells for _ in scores.outcomes[cell[0]][cell[1]]]
    cell_means = stratum_replicates(outcomes, strata, rng, reps).means()[:, :, 0]
    replicates = (cell_means / scores.reference_mean).mean(axis=1)  # each cell once
    return percentile_interval(float(scores.matrix.mean()), replicates, confidence)


@dataclass(frozen=True)
class Row:
    """One leaderboard row."""

    policy: str
    kind: str
    env: str
    success: Interval
    score: Interval | None
    score_method: str  # "runs" | "levels" | ""
    progress: float
    tip_over_rate: float
    flipper_collisions: float
    seeds: int
    episodes: int
    commit: str
    code: str  # the code fingerprint the episodes ran under ("unknown" for files before it was stored)
    command: str
    family_success: dict[str, Interval]
    improvement: float | None  # P(policy > reference) averaged over tasks


def compute_rows(
    results: Sequence[Results],
    edges: Sequence[float] = DEFAULT_BUCKET_EDGES,
    reference_policy: str = REFERENCE_POLICY,
    reps: int = DEFAULT_REPS,
    seed: int = DEFAULT_SEED,
) -> tuple[list[Row], tuple[Task, ...]]:
    """Rows for one suite's results, sorted by normalised score, then success; and the tasks scored.

    Every column counts every episode: a row's numbers depend on its records and the reference's,
    never on which other rows are on the board (:mod:`crawler_gym.evaluation.ranking` says why).
    """
    by_policy = {r.policy: r for r in results}
    reference = by_policy.get(reference_policy)
    reference_rates = task_success_rates(reference.records, edges) if reference else {}
    used: tuple[Task, ...] = ()
    rows: list[Row] = []
    for result in results:
        records = result.records
        if not records:
            continue
        n = len(records)
        successes = sum(r.success for r in records)
        score: Interval | None = None
        method = ""
        improvement: float | None = None
        if reference_rates:
            scores = normalised_scores(records, reference_rates, edges)
            if scores.matrix.size:
                rng = bootstrap_rng(seed)
                if len(scores.runs) >= 2:
                    score, method = mean_interval(scores.matrix, rng, reps), "runs"
                else:
                    score, method = level_bootstrap_interval(scores, rng, reps), "levels"
                used = used or scores.tasks
        if reference is not None:
            improvement = _improvement_over(records, reference.records, edges)
        family_success: dict[str, Interval] = {}
        for family in dict.fromkeys(r.family for r in records):
            fam = [r for r in records if r.family == family]
            family_success[family] = wilson_interval(sum(r.success for r in fam), len(fam))
        meta = result.metadata
        rows.append(
            Row(
                policy=result.policy,
                kind=result.kind,
                env=str(meta.get("env") or _env_label(records)),
                success=wilson_interval(successes, n),
                score=score,
                score_method=method,
                progress=float(np.mean([r.progress for r in records])),
                tip_over_rate=sum(r.tipped_over for r in records) / n,
                flipper_collisions=sum(r.flipper_collisions for r in records) / n,
                seeds=len(set(r.run for r in records)),
                episodes=n,
                commit=str(meta.get("git_commit", "unknown")),
                code=str(meta.get("code_fingerprint", "unknown")),
                command=str(meta.get("command", "")),
                family_success=family_success,
                improvement=improvement,
            )
        )
    rows.sort(key=lambda r: (-(r.score.estimate if r.score else -math.inf), -r.success.estimate, r.policy))
    return rows, used


def _improvement_over(
    records: Sequence[EpisodeRecord], reference: Sequence[EpisodeRecord], edges: Sequence[float]
) -> float | None:
    """rliable's average P(X > Y) over the tasks both have, on per-run success rates."""
    x_cells, y_cells = _task_outcomes(records, edges), _task_outcomes(reference, edges)
    tasks = sorted(set.intersection(*(set(c) for c in x_cells.values()), *(set(c) for c in y_cells.values())))
    if not tasks:
        return None
    x = np.array([[x_cells[run][t].mean() for t in tasks] for run in sorted(x_cells)])
    y = np.array([[y_cells[run][t].mean() for t in tasks] for run in sorted(y_cells)])
    return probability_of_improvement(x, y)


def _env_label(records: Sequence[EpisodeRecord]) -> str:
    envs = list(dict.fromkeys(r.env_id for r in records))
    return envs[0] if len(envs) == 1 else f"{len(envs)} envs"


# --- rendering -------------------------------------------------------------------------------------

COLUMNS: tuple[str, ...] = (
    "policy",
    "kind",
    "env",
    "success [CI]",
    "normalised score [CI]",
    "progress",
    "tip-overs",
    "flipper collisions",
    "seeds",
    "episodes",
    "commit",
    "code",
    "command",
)


def percent_text(interval: Interval) -> str:
    return f"{100 * interval.estimate:.1f} % [{100 * interval.low:.1f}, {100 * interval.high:.1f}]"


def score_text(row: Row) -> str:
    if row.score is None:
        return "n/a"
    text = f"{row.score.estimate:.2f} [{row.score.low:.2f}, {row.score.high:.2f}]"
    return text + (" (levels)" if row.score_method == "levels" else "")


def markdown_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render_rows(rows: Sequence[Row]) -> list[str]:
    """The main table as Markdown lines."""
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "|".join("---" for _ in COLUMNS) + "|"]
    for r in rows:
        cells = [
            r.policy,
            r.kind,
            r.env,
            percent_text(r.success),
            score_text(r),
            f"{r.progress:.2f}",
            f"{100 * r.tip_over_rate:.1f} %",
            f"{r.flipper_collisions:.2f}",
            str(r.seeds),
            str(r.episodes),
            f"`{r.commit}`",
            f"`{r.code}`",
            f"`{r.command}`",
        ]
        lines.append("| " + " | ".join(markdown_cell(c) for c in cells) + " |")
    return lines


def render_family_table(rows: Sequence[Row]) -> list[str]:
    """Success by family (Wilson 95 %), one row per policy."""
    families = list(dict.fromkeys(f for r in rows for f in r.family_success))
    lines = ["| policy | " + " | ".join(families) + " |", "|---|" + "|".join("---" for _ in families) + "|"]
    for r in rows:
        cells = [percent_text(r.family_success[f]) if f in r.family_success else "-" for f in families]
        lines.append(f"| {markdown_cell(r.policy)} | " + " | ".join(cells) + " |")
    return lines


def ranked_results(results: Sequence[Results]) -> list[Results]:
    """The results the leaderboard ranks: all but the partial ones (unchecked files are ranked)."""
    return [r for r in results if not r.coverage.partial]


def suite_edges(suite: str, results: Sequence[Results]) -> tuple[float, ...]:
    """Difficulty-bucket edges stored with the results (all files of a suite must agree)."""
    found = {tuple(r.metadata.get("bucket_edges") or DEFAULT_BUCKET_EDGES) for r in results}
    if len(found) > 1:
        raise ResultsError(
            f"results of suite {suite!r} disagree on bucket_edges: {sorted(found)}; re-run them with one suite file"
        )
    return tuple(float(e) for e in found.pop())


def reference_in(results: Sequence[Results], reference_policy: str) -> str | None:
    return reference_policy if any(r.policy == reference_policy for r in results) else None


def headline_rows(results: Sequence[Results], reference_policy: str) -> list[ranking.RankingRow]:
    """The headline and costs of the ranked results (:mod:`crawler_gym.evaluation.ranking`)."""
    by_policy = {r.policy: r.records for r in results if r.records}
    return ranking.ranking_rows(by_policy, reference_in(results, reference_policy))


def provenance(rows: Sequence[Row]) -> list[str]:
    """One line saying whether every row ran under one code fingerprint (the issue's "one commit")."""
    codes = sorted({r.code for r in rows})
    if not rows:
        return []
    if len(codes) == 1 and codes[0] != "unknown":
        return [
            f"Every row ran under one code fingerprint, `{codes[0]}` (the hash of the episode code, "
            "`crawler_gym.evaluation.fingerprint.code_fingerprint`).",
            "",
        ]
    by_code = {c: [r.policy for r in rows if r.code == c] for c in codes}
    listed = "; ".join(f"`{c}`: " + ", ".join(f"`{p}`" for p in ps) for c, ps in by_code.items())
    return [
        f"**Rows ran under {len(codes)} code fingerprints** ({listed}): episodes from different code are not "
        "comparable; re-run the stale rows.",
        "",
    ]


def render_partial(results: Sequence[Results], suite: str, shown: int = 5) -> list[str]:
    """The partial results of a suite, with the entries each lacks, as Markdown lines (none: no lines)."""
    partial = [r for r in results if r.coverage.partial]
    if not partial:
        return []
    lines = [
        f"### Partial results, not ranked (`{suite}`)",
        "",
        "A results file must hold every entry of its suite for each of its seeds; these do not.",
        "",
        "| policy | file | coverage | missing |",
        "|---|---|---|---|",
    ]
    for result in partial:
        coverage = result.coverage
        total = coverage.expected or 0
        seeds = result.metadata["seeds"]
        counts = [(run, total - len(coverage.missing.get(run, ()))) for run in seeds]
        text = (
            f"{counts[0][1]} of {total} entries"
            if len(seeds) == 1
            else "; ".join(f"run {run}: {n} of {total} entries" for run, n in counts)
        )
        lacking = [e for run in seeds for e in coverage.missing.get(run, ())]
        lacking = list(dict.fromkeys(lacking))
        listed = ", ".join(lacking[:shown]) + (f" and {len(lacking) - shown} more" if len(lacking) > shown else "")
        name = result.path.name if result.path is not None else ""
        lines.append(f"| {markdown_cell(result.policy)} | `{name}` | {text} | {markdown_cell(listed)} |")
    return lines + [""]


def render_comparison(
    results: Sequence[Results], reference_policy: str = REFERENCE_POLICY, reps: int = DEFAULT_REPS
) -> str:
    """Markdown ranking the rows of ``results`` (any results files, one section a suite) against
    ``reference_policy``: the main table, the headline and its costs, and the partial files.

    What ``crawler-gym leaderboard FILE...`` prints; the project's own board adds its figures and notes.
    """
    by_suite: dict[str, list[Results]] = {}
    for result in results:
        by_suite.setdefault(result.suite, []).append(result)
    lines: list[str] = []
    for suite in sorted(by_suite, key=lambda s: (s != "standard", s)):
        suite_results = by_suite[suite]
        ranked = ranked_results(suite_results)
        edges = suite_edges(suite, suite_results)
        rows, used = compute_rows(ranked, edges, reference_policy, reps=reps)
        # one level a cell (the robustness suite): the level bootstrap has nothing to resample
        single = {r.policy for r in ranked if r.records and _one_level_a_cell(r.records, edges)}
        rows = [
            dataclasses.replace(r, score=None, score_method="")
            if r.score_method == "levels" and r.policy in single
            else r
            for r in rows
        ]
        rows.sort(key=lambda r: (-(r.score.estimate if r.score else -math.inf), -r.success.estimate, r.policy))
        used = used if any(r.score is not None for r in rows) else ()
        lines += [f"## Suite `{suite}`", ""]
        none = ["No complete results on this suite: the files below are partial."]
        lines += (render_rows(rows) if rows else none) + [""]
        if used:
            lines += [
                f"Score over {len(used)} cells, normalised by `{reference_policy}`."
                + (" n/a: one run and one level a cell, nothing to resample." if single else ""),
                "",
            ]
        elif rows and single:
            lines += ["No normalised score: one level a cell leaves the level bootstrap nothing to resample.", ""]
        elif rows:
            missing = f"No normalised score: no complete results of the reference `{reference_policy}` on this suite."
            lines += [missing, ""]
        lines += provenance(rows)
        if rows:
            reference = reference_in(ranked, reference_policy)
            lines += ranking.render_ranking(headline_rows(ranked, reference_policy), reference, suite)
        lines += render_partial(suite_results, suite)
    return "\n".join(lines).rstrip() + "\n"


def _one_level_a_cell(records: Sequence[EpisodeRecord], edges: Sequence[float]) -> bool:
    return all(outcomes.size == 1 for cells in _task_outcomes(records, edges).values() for outcomes in cells.values())
