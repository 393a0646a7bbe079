"""Results files and the leaderboard generated from them.

Results file: ``evaluate/results/<policy>__<suite>.json``::

    {
      "format": "crawler_gym.results/1",
      "metadata": {
        "policy": "geometric",            # the row's name
        "policy_specs": ["geometric"],    # what was evaluated, one spec per run (training seed)
        "kind": "reference",              # reference | baseline | agent
        "suite": "standard", "suite_source": "...", "split": "test",
        "bucket_edges": [0.0, 0.2, 0.4, 0.6, 0.8, 1.0],
        "env": "5 envs",                  # the env(s) the policy was trained for / evaluated on
        "seeds": [0],                     # run ids (training seeds) in the records' "run" field
        "git_commit": "abc1234", "command": "crawler-gym eval ...",
        "crawler_gym_version": "0.1.0", "created": "2025-01-01T00:00:00+00:00"
      },
      "records": [ {EpisodeRecord.to_dict()}, ... ]
    }

Scoring (the leaderboard's columns)
-----------------------------------
* **success [CI]**: all episodes of the suite pooled, Wilson 95 % interval.
* **normalised score [CI]**: tasks are the suite's (family, difficulty bucket) cells. The score is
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
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import re
import subprocess
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from crawler_gym.evaluation.metrics import DEFAULT_BUCKET_EDGES, EpisodeRecord, difficulty_bucket, jsonable
from crawler_gym.evaluation.stats import (
    Interval,
    mean_interval,
    mean_of_stack,
    probability_of_improvement,
    wilson_interval,
)

RESULTS_FORMAT = "crawler_gym.results/1"
KINDS: tuple[str, ...] = ("reference", "baseline", "agent")
REFERENCE_POLICY = "geometric"
DEFAULT_REPS = 20_000
BOOTSTRAP_SEED = 20240601  # fixed so that regenerating LEADERBOARD.md gives the same text
_SAFE_RE = re.compile(r"[^A-Za-z0-9_.-]+")
_REQUIRED_METADATA = ("policy", "kind", "suite", "seeds", "command")


class ResultsError(ValueError):
    """A results file that cannot be read or does not follow the format."""


def safe_name(text: str) -> str:
    """``text`` reduced to characters safe in a file name."""
    cleaned = _SAFE_RE.sub("_", text).strip("._")
    if not cleaned:
        raise ValueError(f"cannot make a file name from {text!r}")
    return cleaned


def results_path(results_dir: str | Path, policy: str, suite: str) -> Path:
    """``<results_dir>/<policy>__<suite>.json``."""
    return Path(results_dir) / f"{safe_name(policy)}__{safe_name(suite)}.json"


def default_kind(policy_spec: str) -> str:
    """``reference`` for geometric, ``baseline`` for the other contract names, else ``agent``."""
    if policy_spec == REFERENCE_POLICY:
        return "reference"
    if policy_spec in ("fixed", "synced", "random"):
        return "baseline"
    return "agent"


def git_commit(repo_dir: str | Path | None = None) -> str:
    """Short hash of HEAD of the repository holding ``repo_dir`` (``"unknown"`` outside git)."""
    cwd = Path(repo_dir) if repo_dir is not None else Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=cwd, capture_output=True, text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() or "unknown"


def make_metadata(
    policy: str,
    kind: str,
    suite: str,
    seeds: Sequence[int],
    command: str,
    policy_specs: Sequence[str] = (),
    env: str = "",
    split: str = "test",
    suite_source: str = "",
    commit: str | None = None,
    bucket_edges: Sequence[float] = DEFAULT_BUCKET_EDGES,
) -> dict[str, Any]:
    """The metadata block of a results file."""
    from crawler_gym import __version__

    if kind not in KINDS:
        raise ValueError(f"kind={kind!r} is not one of {list(KINDS)}")
    return {
        "policy": policy,
        "policy_specs": list(policy_specs) or [policy],
        "kind": kind,
        "suite": suite,
        "suite_source": suite_source,
        "split": split,
        "bucket_edges": [float(e) for e in bucket_edges],
        "env": env,
        "seeds": [int(s) for s in seeds],
        "git_commit": commit if commit is not None else git_commit(),
        "command": command,
        "crawler_gym_version": __version__,
        "created": _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat(),
    }


@dataclass
class Results:
    """One results file: metadata and episode records."""

    metadata: dict[str, Any]
    records: list[EpisodeRecord] = field(default_factory=list)

    @property
    def policy(self) -> str:
        return str(self.metadata["policy"])

    @property
    def suite(self) -> str:
        return str(self.metadata["suite"])

    @property
    def kind(self) -> str:
        return str(self.metadata["kind"])


def write_results(path: str | Path, records: Sequence[EpisodeRecord], metadata: Mapping[str, Any]) -> Path:
    """Write a results file (atomically: a reader never sees half a file)."""
    missing = [k for k in _REQUIRED_METADATA if k not in metadata]
    if missing:
        raise ValueError(f"results metadata lacks {missing}; build it with make_metadata()")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"format": RESULTS_FORMAT, "metadata": jsonable(dict(metadata)), "records": [r.to_dict() for r in records]}
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=1, sort_keys=False) + "\n")
    tmp.replace(path)
    return path


def read_results(path: str | Path) -> Results:
    """Read and check a results file."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise ResultsError(f"results file {str(path)!r} does not exist") from None
    except json.JSONDecodeError as error:
        raise ResultsError(f"{path}: not valid JSON ({error})") from None
    if not isinstance(data, dict) or data.get("format") != RESULTS_FORMAT:
        raise ResultsError(f"{path}: not a crawler_gym results file (expected format {RESULTS_FORMAT!r})")
    metadata = data.get("metadata")
    if not isinstance(metadata, dict):
        raise ResultsError(f"{path}: 'metadata' must be a mapping")
    missing = [k for k in _REQUIRED_METADATA if k not in metadata]
    if missing:
        raise ResultsError(f"{path}: metadata lacks {missing}")
    if metadata["kind"] not in KINDS:
        raise ResultsError(f"{path}: kind={metadata['kind']!r} is not one of {list(KINDS)}")
    try:
        records = [EpisodeRecord.from_dict(r) for r in data.get("records", [])]
    except (TypeError, ValueError) as error:
        raise ResultsError(f"{path}: bad episode record: {error}") from None
    return Results(metadata=metadata, records=records)


def load_results_dir(results_dir: str | Path) -> list[Results]:
    """Every ``*.json`` results file of a folder, in name order."""
    folder = Path(results_dir)
    if not folder.is_dir():
        raise ResultsError(f"results folder {str(folder)!r} does not exist")
    return [read_results(p) for p in sorted(folder.glob("*.json"))]


# --- scoring ---------------------------------------------------------------------------------------

Task = tuple[str, str]  # (family, difficulty bucket)


def _task_outcomes(records: Iterable[EpisodeRecord], edges: Sequence[float]) -> dict[int, dict[Task, np.ndarray]]:
    """Per run, per task: the successes (0/1) of its episodes."""
    cells: dict[int, dict[Task, list[float]]] = {}
    for r in records:
        task = (r.family, difficulty_bucket(r.difficulty, edges))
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
    """Rows for one suite's results, sorted by normalised score, then success; and the tasks scored."""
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
    "flipper collisions", "seeds", "episodes", "commit", "command",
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
            f"{r.flipper_collisions:.2f}", str(r.seeds), str(r.episodes), f"`{r.commit}`", f"`{r.command}`",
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
        "Generated by `crawler-gym leaderboard` from `evaluate/results/*.json`; do not edit by hand.",
        f"Success: Wilson 95 % interval over all episodes. Normalised score: success rate per (family, difficulty "
        f"bucket), mean over runs x tasks, divided by `{reference_policy}`'s mean (1 = as often as the reference), with a "
        "stratified-bootstrap 95 % interval over training seeds (rliable); \"(levels)\": one seed, the interval "
        "resamples test levels instead. Tip-overs: share of episodes. Flipper collisions: flipper-wall contacts an episode.",
        "",
        "Submit a row: `crawler-gym eval --policy <model.zip | package.module:factory> --suite standard --name <name>` "
        "(repeat `--policy` for each training seed), then `crawler-gym leaderboard`, and commit "
        "`evaluate/results/<name>__standard.json` with this file. An SB3 zip runs pickled code when loaded: "
        "evaluate only model files you trust.",
        "",
    ]
    if not by_suite:
        lines += ["No results yet: run `crawler-gym eval --policy geometric --suite standard`.", ""]
    for suite in order:
        results = by_suite.get(suite)
        if not results:
            continue
        edges = _suite_edges(suite, results)
        rows, used = compute_rows(results, edges, reference_policy, reps=reps)
        lines += [f"## Suite `{suite}`", ""] + render_rows(rows) + [""]
        if used:
            lines += [f"Score over {len(used)} (family, difficulty) tasks.", ""]
        elif not any(r.policy == reference_policy for r in results):
            lines += [f"No normalised score: results for `{reference_policy}` on this suite are needed.", ""]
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


README_START = "<!-- leaderboard:start -->"
README_END = "<!-- leaderboard:end -->"


def readme_section(results_dir: str | Path, plots_dir: str = "evaluate/plots", suite: str = "standard") -> str:
    """The README's leaderboard: the main columns of ``suite``'s table and its two plots."""
    results = [r for r in load_results_dir(results_dir) if r.suite == suite]
    lines = [README_START, f"Generated by `crawler-gym leaderboard`; the full table with commits and commands is in "
             "[evaluate/LEADERBOARD.md](evaluate/LEADERBOARD.md).", ""]  # fmt: skip
    if results:
        rows, _ = compute_rows(results, _suite_edges(suite, results))
        keep = [0, 1, 3, 4, 5, 6, 7, 8, 9]
        header = [COLUMNS[i] for i in keep]
        lines += ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
        for r in rows:
            cells = [r.policy, r.kind, _pct(r.success), _score(r), f"{r.progress:.2f}", f"{100 * r.tip_over_rate:.1f} %",
                     f"{r.flipper_collisions:.2f}", str(r.seeds), str(r.episodes)]  # fmt: skip
            lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
        name = safe_name(suite)
        lines += ["", f"![success by family]({plots_dir}/success_by_family__{name}.png)",
                  f"![traversability of steps]({plots_dir}/traversability__{name}.png)"]  # fmt: skip
    else:
        lines.append(f"No results for the `{suite}` suite yet.")
    return "\n".join(lines + [README_END])


def update_readme(readme: str | Path, results_dir: str | Path, plots_dir: str = "evaluate/plots") -> bool:
    """Replace the README's marked leaderboard section; False if it has no markers."""
    path = Path(readme)
    text = path.read_text()
    if README_START not in text or README_END not in text:
        return False
    head, rest = text.split(README_START, 1)
    _, tail = rest.split(README_END, 1)
    path.write_text(head + readme_section(results_dir, plots_dir) + tail)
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
