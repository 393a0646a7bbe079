"""The leaderboard generated from results files (their format and checks: :mod:`crawler_gym.evaluation.results`).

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
difference to the reference) and what the success cost (:mod:`crawler_gym.evaluation.ranking`),
the success-against-cost figure (:mod:`crawler_gym.evaluation.cost_plots`) and a cost-aware score
with its sensitivity to its constants (:mod:`crawler_gym.evaluation.cost_score`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from crawler_gym.contract import POLICY_NAMES
from crawler_gym.evaluation import cell_plots, cost_score, ranking, robustness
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
    Interval,
    mean_interval,
    mean_of_stack,
    probability_of_improvement,
    wilson_interval,
)

REFERENCE_POLICY = "geometric"
DEFAULT_REPS = 20_000
BOOTSTRAP_SEED = 20240601  # fixed so that regenerating LEADERBOARD.md gives the same text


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


def task_success_rates(records: Iterable[EpisodeRecord], edges: Sequence[float] = DEFAULT_BUCKET_EDGES) -> dict[Task, float]:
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
    estimate = float(scores.matrix.mean())
    stack = np.empty((reps, len(scores.runs), len(scores.tasks)), dtype=np.float64)
    for i, run in enumerate(scores.runs):
        for j, task in enumerate(scores.tasks):
            outcomes = scores.outcomes[run][task]
            draws = outcomes[rng.integers(0, outcomes.size, size=(reps, outcomes.size))].mean(axis=1)
            stack[:, i, j] = draws / scores.reference_mean
    replicates = mean_of_stack(stack)
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.percentile(replicates, [100 * alpha, 100 * (1 - alpha)])
    return Interval(estimate, float(lo), float(hi))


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
    seed: int = BOOTSTRAP_SEED,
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
                rng = np.random.default_rng(seed)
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


def _improvement_over(records: Sequence[EpisodeRecord], reference: Sequence[EpisodeRecord], edges: Sequence[float]) -> float | None:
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
    "policy", "kind", "env", "success [CI]", "normalised score [CI]", "progress", "tip-overs",
    "flipper collisions", "seeds", "episodes", "commit", "code", "command",
)  # fmt: skip


def _pct(interval: Interval) -> str:
    return f"{100 * interval.estimate:.1f} % [{100 * interval.low:.1f}, {100 * interval.high:.1f}]"


def _score(row: Row) -> str:
    if row.score is None:
        return "n/a"
    text = f"{row.score.estimate:.2f} [{row.score.low:.2f}, {row.score.high:.2f}]"
    return text + (" (levels)" if row.score_method == "levels" else "")


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render_rows(rows: Sequence[Row]) -> list[str]:
    """The main table as Markdown lines."""
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "|".join("---" for _ in COLUMNS) + "|"]
    for r in rows:
        cells = [
            r.policy, r.kind, r.env, _pct(r.success), _score(r), f"{r.progress:.2f}", f"{100 * r.tip_over_rate:.1f} %",
            f"{r.flipper_collisions:.2f}", str(r.seeds), str(r.episodes), f"`{r.commit}`", f"`{r.code}`", f"`{r.command}`",
        ]  # fmt: skip
        lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return lines


def render_family_table(rows: Sequence[Row]) -> list[str]:
    """Success by family (Wilson 95 %), one row per policy."""
    families = list(dict.fromkeys(f for r in rows for f in r.family_success))
    lines = ["| policy | " + " | ".join(families) + " |", "|---|" + "|".join("---" for _ in families) + "|"]
    for r in rows:
        cells = [_pct(r.family_success[f]) if f in r.family_success else "-" for f in families]
        lines.append(f"| {_cell(r.policy)} | " + " | ".join(cells) + " |")
    return lines


def render_leaderboard(
    results_dir: str | Path,
    suites: Sequence[str] | None = None,
    reference_policy: str = REFERENCE_POLICY,
    reps: int = DEFAULT_REPS,
) -> str:
    """LEADERBOARD.md text from every results file in ``results_dir`` (one section a suite)."""
    all_results = load_results_dir(results_dir)
    by_suite: dict[str, list[Results]] = {}
    for result in all_results:
        by_suite.setdefault(result.suite, []).append(result)
    order = list(suites) if suites else sorted(by_suite, key=lambda s: (s != "standard", s))
    lines = [
        "# crawler_gym leaderboard",
        "",
        f"Generated by `crawler-gym leaderboard` from `{Path(results_dir).as_posix()}/*.json`; do not edit by hand.",
        "Episode outcome (benchmark v1): success = the goal reached without tipping over within the level's time budget, "
        "2 x its course length / the commanded speed; a stall does not end an episode, its time is recorded.",
        "",
        f"Success: Wilson 95 % interval over all episodes. Normalised score: success rate per cell, "
        f"mean over runs x cells, divided by `{reference_policy}`'s mean (1 = as often as the reference), with a "
        "stratified-bootstrap 95 % interval over training seeds (rliable); \"(levels)\": one seed, the interval "
        "resamples test levels instead. Tip-overs: share of episodes. Flipper collisions: flipper-wall contacts an episode.",
        "",
        "Submit a row: `crawler-gym eval --policy <model.zip | package.module:factory> --suite standard --name <name>` "
        "(repeat `--policy` for each training seed) and the same with `--suite robustness`, then `crawler-gym leaderboard`, "
        "and commit `evaluate/results/<name>__standard.json` and `<name>__robustness.json` with this file. The protocol, "
        "the suites and the ranking: docs/benchmark.md. An SB3 zip runs pickled code when loaded: evaluate only model "
        "files you trust.",
        "",
    ]
    if not by_suite:
        lines += ["No results yet: run `crawler-gym eval --policy geometric --suite standard`.", ""]
    for suite in order:
        results = by_suite.get(suite)
        if not results:
            continue
        edges = _suite_edges(suite, results)
        ranked = ranked_results(results)
        rows, used = compute_rows(ranked, edges, reference_policy, reps=reps)
        by_policy = {r.policy: r.records for r in ranked if r.records}
        robustness_table = robustness.render_robustness({r.policy: by_policy[r.policy] for r in rows}, suite)
        if robustness_table:  # one level a cell: the score's level bootstrap has nothing to resample
            rows, used = [dataclasses.replace(r, score=None, score_method="") for r in rows], ()
        table = render_rows(rows) if rows else ["No complete results on this suite: the files below are partial."]
        lines += [f"## Suite `{suite}`", ""] + table + [""]
        if used:
            lines += [f"Score over {len(used)} cells.", ""]
        elif not any(r.policy == reference_policy for r in ranked) and not robustness_table:
            partial_reference = any(r.policy == reference_policy for r in results)
            lines += [f"No normalised score: results for `{reference_policy}` on this suite are needed"
                      + (" (its file is partial, see below)." if partial_reference else "."), ""]  # fmt: skip
        lines += _provenance(rows)
        unchecked = [r.policy for r in ranked if not r.coverage.checked]
        if unchecked:
            lines += ["Coverage not checked (the suite is not built in and the file lists no `suite_entries`): "
                      + ", ".join(f"`{p}`" for p in unchecked) + ".", ""]  # fmt: skip
        if robustness_table:  # a robustness suite: its conditions are the comparison, the other sections mix them
            lines += robustness_table + render_partial(results, suite)
            continue
        if rows:
            ranking_rows = _ranking_rows(ranked, reference_policy)
            reference_in = _reference_in(ranked, reference_policy)
            lines += ranking.reading_guide(ranking_rows, reference_in, {r.policy: r.records for r in ranked if r.records})
            lines += ranking.render_ranking(ranking_rows, reference_in, suite)
            # LEADERBOARD.md sits in evaluate/, beside the plots folder that `crawler-gym leaderboard` writes by default
            lines += [f"![success against cost](plots/success_vs_cost__{safe_name(suite)}.png)", ""]
            lines += cost_score.render_sensitivity({r.policy: r.records for r in ranked if r.records}, suite)
            if cell_plots.has_design_cells({r.policy: r.records for r in ranked}):
                lines += [f"### Success by cell (`{suite}`)", "", CELLS_NOTE, "",
                          f"![success by cell](plots/cells__{safe_name(suite)}.png)", ""]  # fmt: skip
        lines += render_partial(results, suite)
        if rows:
            lines += [f"### Success by family (`{suite}`)", ""] + render_family_table(rows) + [""]
        improvements = [(r.policy, r.improvement) for r in rows if r.improvement is not None and r.policy != reference_policy]
        if improvements:
            lines += [
                f"### Probability of improvement over `{reference_policy}` (`{suite}`)",
                "",
                "P(policy's success rate on a task > the reference's), ties one half, averaged over tasks (rliable).",
                "",
                "| policy | P(improvement) |",
                "|---|---|",
            ]
            lines += [f"| {_cell(p)} | {v:.2f} |" for p, v in improvements] + [""]
    return "\n".join(lines).rstrip() + "\n"


CELLS_NOTE = (
    "Each square is one cell of the suite's factorial grid (suite_design.py), its number the successes out of its "
    "levels; pale squares: cells where every row had the same outcome on every level (they move no row against another)."
)


def _provenance(rows: Sequence[Row]) -> list[str]:
    """One line saying whether every row ran under one code fingerprint (the issue's "one commit")."""
    codes = sorted({r.code for r in rows})
    if not rows:
        return []
    if len(codes) == 1 and codes[0] != "unknown":
        return [f"Every row ran under one code fingerprint, `{codes[0]}` (the hash of the episode code, "
                "`crawler_gym.evaluation.fingerprint.code_fingerprint`).", ""]  # fmt: skip
    by_code = {c: [r.policy for r in rows if r.code == c] for c in codes}
    listed = "; ".join(f"`{c}`: " + ", ".join(f"`{p}`" for p in ps) for c, ps in by_code.items())
    return [f"**Rows ran under {len(codes)} code fingerprints** ({listed}): episodes from different code are not "
            "comparable; re-run the stale rows.", ""]  # fmt: skip


def ranked_results(results: Sequence[Results]) -> list[Results]:
    """The results the leaderboard ranks: all but the partial ones (unchecked files are ranked)."""
    return [r for r in results if not r.coverage.partial]


def render_partial(results: Sequence[Results], suite: str, shown: int = 5) -> list[str]:
    """The partial results of a suite, with the entries each lacks, as Markdown lines (none: no lines)."""
    partial = [r for r in results if r.coverage.partial]
    if not partial:
        return []
    lines = [f"### Partial results, not ranked (`{suite}`)", "",
             "A results file must hold every entry of its suite for each of its seeds; these do not.", "",
             "| policy | file | coverage | missing |", "|---|---|---|---|"]  # fmt: skip
    for result in partial:
        coverage = result.coverage
        total = coverage.expected or 0
        seeds = result.metadata["seeds"]
        counts = [(run, total - len(coverage.missing.get(run, ()))) for run in seeds]
        text = f"{counts[0][1]} of {total} entries" if len(seeds) == 1 else "; ".join(f"run {run}: {n} of {total} entries" for run, n in counts)
        lacking = [e for run in seeds for e in coverage.missing.get(run, ())]
        lacking = list(dict.fromkeys(lacking))
        listed = ", ".join(lacking[:shown]) + (f" and {len(lacking) - shown} more" if len(lacking) > shown else "")
        name = result.path.name if result.path is not None else ""
        lines.append(f"| {_cell(result.policy)} | `{name}` | {text} | {_cell(listed)} |")
    return lines + [""]


README_START = "<!-- leaderboard:start -->"
README_END = "<!-- leaderboard:end -->"


def readme_section(results_dir: str | Path, plots_dir: str = "evaluate/plots", suite: str = "standard") -> str:
    """The README's headline, written between its markers: ``suite``'s main columns, one plot, no prose."""
    results = ranked_results([r for r in load_results_dir(results_dir) if r.suite == suite])
    intro = (
        "Generated by `crawler-gym leaderboard` from the results files; the full board with commits, commands "
        "and notes is [evaluate/LEADERBOARD.md](evaluate/LEADERBOARD.md)."
    )
    lines = [intro, ""]
    if results:
        rows = {r.policy: r for r in compute_rows(results, _suite_edges(suite, results))[0]}
        reference = _reference_in(results, REFERENCE_POLICY)
        header = ["policy", "kind", "success [CI]", *ranking.readme_headings(reference), "normalised score [CI]", "tip-overs", "episodes"]
        lines += ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
        for ranked_row in _ranking_rows(results, REFERENCE_POLICY):  # best family-weighted success first
            r = rows[ranked_row.policy]
            cells = [r.policy, r.kind, _pct(r.success), *ranking.readme_cells(ranked_row), _score(r),
                     f"{100 * r.tip_over_rate:.1f} %", str(r.episodes)]  # fmt: skip
            lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
        lines += ["", "Costs: means over the successful episodes, see the leaderboard's notes.", ""]
        lines += _provenance(list(rows.values()))
        lines.append(f"![success against cost]({plots_dir}/success_vs_cost__{safe_name(suite)}.png)")
    else:
        lines.append(f"No results for the `{suite}` suite yet.")
    return "\n".join(lines)


def update_between_markers(text: str, start: str, end: str, block: str) -> str:
    """``text`` with everything between its ``start`` and ``end`` markers replaced by ``block`` (the markers kept)."""
    if text.count(start) != 1 or text.count(end) != 1 or text.index(start) > text.index(end):
        found = f"found {text.count(start)} and {text.count(end)}"
        raise ValueError(f"expected one {start!r} and, after it, one {end!r}; {found}")
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    return f"{head}{start}\n{block}\n{end}{tail}"


def _reference_in(results: Sequence[Results], reference_policy: str) -> str | None:
    return reference_policy if any(r.policy == reference_policy for r in results) else None


def _ranking_rows(results: Sequence[Results], reference_policy: str) -> list[ranking.RankingRow]:
    """The headline and costs of the ranked results (:mod:`crawler_gym.evaluation.ranking`)."""
    by_policy = {r.policy: r.records for r in results if r.records}
    return ranking.ranking_rows(by_policy, _reference_in(results, reference_policy))


def update_readme(readme: str | Path, results_dir: str | Path, plots_dir: str = "evaluate/plots") -> bool:
    """Replace the README's marked leaderboard section; False if it has no markers."""
    path = Path(readme)
    text = path.read_text()
    if README_START not in text or README_END not in text:
        return False
    path.write_text(update_between_markers(text, README_START, README_END, readme_section(results_dir, plots_dir)))
    return True


def _suite_edges(suite: str, results: Sequence[Results]) -> tuple[float, ...]:
    """Difficulty-bucket edges stored with the results (all files of a suite must agree)."""
    found = {tuple(r.metadata.get("bucket_edges") or DEFAULT_BUCKET_EDGES) for r in results}
    if len(found) > 1:
        raise ResultsError(f"results of suite {suite!r} disagree on bucket_edges: {sorted(found)}; re-run them with one suite file")
    return tuple(float(e) for e in found.pop())


def write_leaderboard(results_dir: str | Path, out_path: str | Path, **kwargs: Any) -> Path:
    """Render and write LEADERBOARD.md."""
    out = Path(out_path)
    out.write_text(render_leaderboard(results_dir, **kwargs))
    return out
