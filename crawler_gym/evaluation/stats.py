"""Every statistic the project reports: Wilson intervals, IQM, stratified, paired and hierarchical bootstrap.

Every table and plot resamples through this module, from one generator (:func:`bootstrap_rng`,
seeded with :data:`DEFAULT_SEED`), so regenerating a table gives the same text. New work uses
:data:`DEFAULT_RESAMPLES` replicates; the v1 board's tables keep the counts they were published with
(named where they are used), because a different count moves interval ends by Monte Carlo noise.

Three shapes of input, by what a row is:

* **runs x tasks** (rliable): a matrix ``(num_runs, num_tasks)``; a *run* is one independent
  training seed of a policy, a *task* one cell of the benchmark (a family, or a family x difficulty
  bucket). :func:`iqm_interval`, :func:`mean_interval` and :func:`probability_of_improvement_interval`
  resample runs with replacement independently within each task (rliable's ``StratifiedBootstrap``,
  ``task_bootstrap=False``; P(X > Y) resamples the runs of X and of Y independently, rliable's
  ``StratifiedIndependentBootstrap``). The IQM is the 25 % trimmed mean over every entry; P(X > Y)
  is the Mann-Whitney U statistic of each task over ``n_x * n_y`` (ties one half), averaged over tasks.
* **levels with strata**: ``values`` of shape ``(rows,)`` or ``(rows, columns)``; a *row* is one
  test level (or episode), ``strata`` gives each row's stratum (its family or cell), and the columns
  are quantities measured on the same levels (policies, for a paired comparison: every column sees
  the same drawn levels). :func:`stratified_bootstrap` resamples the rows within each stratum;
  ``weighting="strata"`` averages the strata's means (each family once), ``"rows"`` pools every row.
  :func:`paired_difference_interval` resamples the per-level differences of two policies.
* **seeds x levels** (hierarchical): one matrix ``(num_seeds, num_levels)`` per policy; a *row* is one
  training seed, a *column* one test level, the same levels in the same order for every seed and
  policy, and ``strata`` labels the columns. :func:`hierarchical_bootstrap` resamples the seeds of
  each policy (independently: seed 0 of one policy has nothing to do with seed 0 of another), then
  the levels within each stratum, the same drawn levels for every seed and policy (every seed ran
  the same levels, so a hard level stays hard in every resample and the level variance is not
  averaged away over seeds). A policy with one seed reduces to :func:`stratified_bootstrap`.

Draw order, part of the contract because a committed table depends on it: the level bootstraps draw
one ``rng.integers(0, n, size=(reps, n))`` per stratum, strata in sorted order of their labels, rows
of a stratum in input order; the hierarchical one draws each policy's seeds the same way, in the
policies' order, before the strata's levels. Unlike rliable (which draws from NumPy's global state),
every resampling takes an explicit ``np.random.Generator``; ``None`` means ``bootstrap_rng()``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.stats

DEFAULT_SEED = 20240601  # fixed so that regenerating a table gives the same text
DEFAULT_RESAMPLES = 10_000  # a 95 % end's Monte Carlo error: about 0.03 bootstrap standard errors
WEIGHTINGS = ("strata", "rows")  # a stratified mean: each stratum once, or every row once

# Bootstrap replicates are evaluated in blocks so memory stays bounded (reps x runs x tasks floats).
_BLOCK_ELEMENTS = 4_000_000


@dataclass(frozen=True)
class Interval:
    """A point estimate with a two-sided confidence interval."""

    estimate: float
    low: float
    high: float

    def as_dict(self) -> dict[str, float]:
        """JSON-friendly form."""
        return {"estimate": self.estimate, "low": self.low, "high": self.high}


def _check_confidence(confidence: float) -> None:
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence!r}")


def wilson_interval(successes: int, trials: int, confidence: float = 0.95) -> Interval:
    """Wilson score interval for a binomial proportion ``successes / trials``.

    Unlike the normal (Wald) interval it stays inside [0, 1] and does not collapse to a point at
    0 or ``trials`` successes, which matters for small per-bucket counts.
    """
    if isinstance(successes, bool) or isinstance(trials, bool):
        raise TypeError("successes and trials must be integers, not bool")
    if int(successes) != successes or int(trials) != trials:
        raise ValueError(f"successes and trials must be integers, got {successes!r}, {trials!r}")
    successes, trials = int(successes), int(trials)
    if trials <= 0:
        raise ValueError(f"trials must be >= 1, got {trials}")
    if not 0 <= successes <= trials:
        raise ValueError(f"successes must lie in [0, trials={trials}], got {successes}")
    _check_confidence(confidence)
    z = float(scipy.stats.norm.ppf(0.5 + confidence / 2.0))
    p_hat = successes / trials
    z2_n = z * z / trials
    centre = (p_hat + z2_n / 2.0) / (1.0 + z2_n)
    half = z / (1.0 + z2_n) * math.sqrt(p_hat * (1.0 - p_hat) / trials + z2_n / (4.0 * trials))
    # The interval always holds p_hat and lies in [0, 1]; clamp the rounding noise at k = 0 and k = n.
    low = min(max(0.0, centre - half), p_hat)
    high = max(min(1.0, centre + half), p_hat)
    return Interval(p_hat, low, high)


def _as_score_matrix(scores: np.ndarray, name: str = "scores") -> np.ndarray:
    matrix = np.asarray(scores, dtype=np.float64)
    if matrix.ndim != 2:
        raise ValueError(f"{name} must be a (num_runs, num_tasks) matrix, got shape {matrix.shape}")
    if matrix.shape[0] < 1 or matrix.shape[1] < 1:
        raise ValueError(f"{name} needs at least one run and one task, got shape {matrix.shape}")
    if not np.all(np.isfinite(matrix)):
        raise ValueError(f"{name} contains NaN or inf; drop those tasks before aggregating")
    return matrix


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean (25 % trimmed mean) over every entry of a (runs, tasks) matrix."""
    matrix = _as_score_matrix(scores)
    return float(scipy.stats.trim_mean(matrix, proportiontocut=0.25, axis=None))


def iqm_of_stack(samples: np.ndarray) -> np.ndarray:
    """IQM of each matrix of a (reps, runs, tasks) stack (the trimming of ``scipy.stats.trim_mean``)."""
    flat = np.asarray(samples, dtype=np.float64).reshape(samples.shape[0], -1)
    return scipy.stats.trim_mean(flat, proportiontocut=0.25, axis=1)


def bootstrap_rng(seed: int = DEFAULT_SEED) -> np.random.Generator:
    """The generator every bootstrap draws from: NumPy's default (PCG64) seeded with ``seed``."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return np.random.default_rng(int(seed))


def _generator(rng: np.random.Generator | None) -> np.random.Generator:
    if rng is None:
        return bootstrap_rng()
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator (see bootstrap_rng) or None, got {type(rng).__name__}")
    return rng


def _check_reps(reps: int) -> None:
    if isinstance(reps, bool) or not isinstance(reps, (int, np.integer)) or reps < 1:
        raise ValueError(f"reps must be an integer >= 1, got {reps!r}")


def percentile_interval(estimate: float, replicates: np.ndarray, confidence: float = 0.95) -> Interval:
    """``estimate`` with the percentile interval of its bootstrap ``replicates``."""
    _check_confidence(confidence)
    values = np.asarray(replicates, dtype=np.float64)
    if values.ndim != 1 or values.size == 0:
        raise ValueError(f"replicates must be a non-empty 1-D array, got shape {values.shape}")
    alpha = (1.0 - confidence) / 2.0
    low, high = np.percentile(values, [100.0 * alpha, 100.0 * (1.0 - alpha)])
    return Interval(float(estimate), float(low), float(high))


# --- runs x tasks (rliable) -----------------------------------------------------------------------


def stratified_bootstrap_replicates(
    scores: np.ndarray,
    statistic: Callable[[np.ndarray], np.ndarray],
    rng: np.random.Generator | None = None,
    reps: int = DEFAULT_RESAMPLES,
) -> np.ndarray:
    """Bootstrap replicates of ``statistic`` resampling the runs (rows) of a (runs, tasks) matrix within each task.

    ``statistic`` maps a (reps_block, runs, tasks) stack of resampled matrices to one value per
    resampled matrix.
    """
    matrix = _as_score_matrix(scores)
    _check_reps(reps)
    rng = _generator(rng)
    num_runs, num_tasks = matrix.shape
    block = max(1, _BLOCK_ELEMENTS // matrix.size)
    task_index = np.arange(num_tasks)[None, None, :]
    out = np.empty(reps, dtype=np.float64)
    for start in range(0, reps, block):
        count = min(block, reps - start)
        run_index = rng.integers(0, num_runs, size=(count, num_runs, num_tasks))
        out[start : start + count] = statistic(matrix[run_index, task_index])
    return out


def iqm_interval(
    scores: np.ndarray,
    rng: np.random.Generator | None = None,
    reps: int = DEFAULT_RESAMPLES,
    confidence: float = 0.95,
) -> Interval:
    """IQM of a (runs, tasks) matrix with rliable's stratified-bootstrap percentile interval (runs resampled per task).

    With a single run every resample is the original matrix and the interval is a point: the
    uncertainty over training seeds cannot be estimated from one seed.
    """
    return _stratified_interval(scores, iqm(scores), iqm_of_stack, rng, reps, confidence)


def mean_of_stack(samples: np.ndarray) -> np.ndarray:
    """Mean of each matrix of a (reps, runs, tasks) stack."""
    return np.asarray(samples, dtype=np.float64).reshape(samples.shape[0], -1).mean(axis=1)


def mean_interval(
    scores: np.ndarray,
    rng: np.random.Generator | None = None,
    reps: int = DEFAULT_RESAMPLES,
    confidence: float = 0.95,
) -> Interval:
    """Mean over a (runs, tasks) matrix with the stratified-bootstrap percentile interval (as :func:`iqm_interval`)."""
    return _stratified_interval(scores, float(_as_score_matrix(scores).mean()), mean_of_stack, rng, reps, confidence)


def _stratified_interval(
    scores: np.ndarray,
    estimate: float,
    statistic: Callable[[np.ndarray], np.ndarray],
    rng: np.random.Generator | None,
    reps: int,
    confidence: float,
) -> Interval:
    _check_confidence(confidence)
    replicates = stratified_bootstrap_replicates(scores, statistic, rng, reps)
    return percentile_interval(estimate, replicates, confidence)


def _task_improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) + 0.5 P(X = Y) per task for stacks of samples.

    ``x``: (..., n_x, tasks), ``y``: (..., n_y, tasks); returns (..., tasks).
    """
    diff = x[..., :, None, :] - y[..., None, :, :]
    wins = (diff > 0).mean(axis=(-3, -2))
    ties = (diff == 0).mean(axis=(-3, -2))
    return wins + 0.5 * ties


def probability_of_improvement(scores_x: np.ndarray, scores_y: np.ndarray) -> float:
    """Average over tasks of P(X > Y) (Mann-Whitney U / (n_x n_y), ties counted one half)."""
    x = _as_score_matrix(scores_x, "scores_x")
    y = _as_score_matrix(scores_y, "scores_y")
    if x.shape[1] != y.shape[1]:
        raise ValueError(f"scores_x and scores_y need the same tasks, got {x.shape[1]} and {y.shape[1]} columns")
    return float(_task_improvement(x, y).mean())


def probability_of_improvement_interval(
    scores_x: np.ndarray,
    scores_y: np.ndarray,
    rng: np.random.Generator | None = None,
    reps: int = DEFAULT_RESAMPLES,
    confidence: float = 0.95,
) -> Interval:
    """P(X > Y) with a percentile interval, runs of X and Y resampled independently per task."""
    _check_confidence(confidence)
    x = _as_score_matrix(scores_x, "scores_x")
    y = _as_score_matrix(scores_y, "scores_y")
    estimate = probability_of_improvement(x, y)
    _check_reps(reps)
    rng = _generator(rng)
    num_tasks = x.shape[1]
    task_index = np.arange(num_tasks)[None, None, :]
    block = max(1, _BLOCK_ELEMENTS // (x.shape[0] * y.shape[0] * num_tasks))
    replicates = np.empty(reps, dtype=np.float64)
    for start in range(0, reps, block):
        count = min(block, reps - start)
        x_index = rng.integers(0, x.shape[0], size=(count, x.shape[0], num_tasks))
        y_index = rng.integers(0, y.shape[0], size=(count, y.shape[0], num_tasks))
        per_task = _task_improvement(x[x_index, task_index], y[y_index, task_index])
        replicates[start : start + count] = per_task.mean(axis=-1)
    return percentile_interval(estimate, replicates, confidence)


# --- levels with strata ---------------------------------------------------------------------------


def _as_level_values(values: np.ndarray, name: str = "values") -> np.ndarray:
    """``values`` as a finite (rows, columns) table; a 1-D input is one column."""
    array = np.asarray(values, dtype=np.float64)
    if array.ndim not in (1, 2):
        raise ValueError(f"{name} must be (rows,) or (rows, columns), one row a level; got shape {array.shape}")
    if array.size == 0:
        raise ValueError(f"{name} is empty (shape {array.shape}); a bootstrap needs at least one row and column")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} contains NaN or inf; drop those levels before resampling")
    return array.reshape(array.shape[0], -1)


def _strata_rows(
    strata: Sequence[Hashable] | None, num_rows: int, what: str = "row"
) -> list[tuple[Hashable, np.ndarray]]:
    """(label, indices of its rows) per stratum, in sorted label order; one stratum when ``strata`` is None."""
    if strata is None:
        return [(None, np.arange(num_rows))]
    labels = list(strata)
    if len(labels) != num_rows:
        raise ValueError(f"strata has {len(labels)} labels for {num_rows} {what}s; give one label a {what}")
    rows: dict[Hashable, list[int]] = {}
    try:
        for index, label in enumerate(labels):
            rows.setdefault(label, []).append(index)
        order = sorted(rows)
    except TypeError as error:
        raise ValueError(f"strata labels must be hashable and sortable (str, int, tuples of them): {error}") from None
    return [(label, np.asarray(rows[label])) for label in order]


def _check_weighting(weighting: str) -> None:
    if weighting not in WEIGHTINGS:
        raise ValueError(f"weighting must be one of {WEIGHTINGS}, got {weighting!r}")


def _weighted(stratum_sums: Sequence[np.ndarray], sizes: Sequence[int], weighting: str) -> np.ndarray:
    """The mean over strata of their means (``"strata"``) or over every row (``"rows"``), from per-stratum sums.

    Accumulated stratum by stratum in order, so that a caller's earlier loop gives the same floats.
    """
    total = np.zeros_like(stratum_sums[0])
    if weighting == "rows":
        for sums in stratum_sums:
            total += sums
        return total / int(np.sum(sizes))
    for sums, size in zip(stratum_sums, sizes):
        total += sums / size
    return total / len(sizes)


@dataclass(frozen=True)
class StratumReplicates:
    """Per-stratum sums of bootstrap resamples: ``sums[r, s, c]`` sums column ``c`` over stratum ``s``'s drawn rows."""

    labels: tuple[Hashable, ...]  # the strata in draw order (sorted)
    sizes: np.ndarray  # (strata,) rows per stratum
    sums: np.ndarray  # (reps, strata, columns)

    def means(self) -> np.ndarray:
        """(reps, strata, columns): each stratum's mean in each replicate."""
        return self.sums / self.sizes[None, :, None]

    def combined(self, weighting: str = "strata") -> np.ndarray:
        """(reps, columns): the stratified mean of each replicate (:data:`WEIGHTINGS`)."""
        _check_weighting(weighting)
        return _weighted([self.sums[:, s, :] for s in range(len(self.labels))], list(self.sizes), weighting)


def stratum_replicates(
    values: np.ndarray,
    strata: Sequence[Hashable] | None = None,
    rng: np.random.Generator | None = None,
    reps: int = DEFAULT_RESAMPLES,
) -> StratumReplicates:
    """Resample the rows of ``values`` with replacement within each stratum, every column on the same draws."""
    table = _as_level_values(values)
    groups = _strata_rows(strata, table.shape[0])
    _check_reps(reps)
    rng = _generator(rng)
    sums = np.empty((reps, len(groups), table.shape[1]), dtype=np.float64)
    for s, (_, rows) in enumerate(groups):
        by_column = np.ascontiguousarray(table[rows].T)  # (columns, n): sums run over contiguous memory
        draws = rng.integers(0, rows.size, size=(reps, rows.size))
        block = max(1, _BLOCK_ELEMENTS // by_column.size)
        for start in range(0, reps, block):
            sums[start : start + block, s, :] = by_column[:, draws[start : start + block]].sum(axis=2).T
    return StratumReplicates(tuple(label for label, _ in groups), np.array([r.size for _, r in groups]), sums)


def stratified_bootstrap(
    values: np.ndarray,
    strata: Sequence[Hashable] | None = None,
    rng: np.random.Generator | None = None,
    reps: int = DEFAULT_RESAMPLES,
    weighting: str = "strata",
) -> np.ndarray:
    """Replicates of the stratified mean of ``values``' rows, rows resampled within each stratum.

    ``values``: (rows,) or (rows, columns), one row a level. Returns (reps,) or (reps, columns).
    """
    _check_weighting(weighting)
    replicates = stratum_replicates(values, strata, rng, reps).combined(weighting)
    return replicates[:, 0] if np.ndim(values) == 1 else replicates


def stratified_mean(
    values: np.ndarray, strata: Sequence[Hashable] | None = None, weighting: str = "strata"
) -> float | np.ndarray:
    """The stratified mean of ``values``' rows (a float for 1-D values, one per column for 2-D)."""
    _check_weighting(weighting)
    table = _as_level_values(values)
    groups = _strata_rows(strata, table.shape[0])
    sums = [np.ascontiguousarray(table[rows].T).sum(axis=1) for _, rows in groups]  # summed as the replicates are
    estimate = _weighted(sums, [rows.size for _, rows in groups], weighting)
    return float(estimate[0]) if np.ndim(values) == 1 else estimate


def stratified_interval(
    values: np.ndarray,
    strata: Sequence[Hashable] | None = None,
    rng: np.random.Generator | None = None,
    reps: int = DEFAULT_RESAMPLES,
    confidence: float = 0.95,
    weighting: str = "strata",
) -> Interval:
    """Stratified mean of 1-D ``values`` (one a level) with its level-bootstrap percentile interval."""
    _check_confidence(confidence)
    if np.ndim(values) != 1:
        raise ValueError(f"values must be 1-D (one value a level), got shape {np.shape(values)}")
    replicates = stratified_bootstrap(values, strata, rng, reps, weighting)
    return percentile_interval(stratified_mean(values, strata, weighting), replicates, confidence)


def paired_difference_interval(
    values_a: np.ndarray,
    values_b: np.ndarray,
    strata: Sequence[Hashable] | None = None,
    rng: np.random.Generator | None = None,
    reps: int = DEFAULT_RESAMPLES,
    confidence: float = 0.95,
    weighting: str = "strata",
) -> Interval:
    """Stratified mean of ``a - b`` over levels both ran (row i of each is the same level), levels resampled.

    The levels' shared difficulty cancels inside each replicate; identical inputs give exactly [0, 0].
    """
    a = np.asarray(values_a, dtype=np.float64)
    b = np.asarray(values_b, dtype=np.float64)
    if a.ndim != 1 or a.shape != b.shape:
        raise ValueError(f"values_a and values_b must be 1-D of one length (a value a level), got {a.shape}, {b.shape}")
    return stratified_interval(a - b, strata, rng, reps, confidence, weighting)


# --- seeds x levels (hierarchical) ----------------------------------------------------------------


def _as_seed_level_matrices(groups: np.ndarray | Sequence[np.ndarray]) -> tuple[list[np.ndarray], bool]:
    """The policies' finite (seeds, levels) matrices, all with the same levels; True when one matrix was given."""
    single = isinstance(groups, np.ndarray) and groups.ndim == 2
    raw = [groups] if single else list(groups)
    if not raw:
        raise ValueError("no (seeds, levels) matrix given; pass one per policy")
    matrices = []
    for i, group in enumerate(raw):
        matrix = np.asarray(group, dtype=np.float64)
        if matrix.ndim != 2 or matrix.shape[0] < 1 or matrix.shape[1] < 1:
            raise ValueError(f"matrix {i} must be (seeds, levels), one row a training seed, got shape {matrix.shape}")
        if not np.all(np.isfinite(matrix)):
            raise ValueError(f"matrix {i} contains NaN or inf; every seed must have run every level")
        matrices.append(matrix)
    levels = {m.shape[1] for m in matrices}
    if len(levels) > 1:
        raise ValueError(f"every policy's matrix needs the same levels (columns), got {sorted(levels)} columns")
    return matrices, single


def hierarchical_mean(matrix: np.ndarray, strata: Sequence[Hashable] | None = None, weighting: str = "strata") -> float:
    """Mean over seeds of each seed's stratified mean over levels, for one (seeds, levels) matrix."""
    (table,), _ = _as_seed_level_matrices(np.asarray(matrix, dtype=np.float64))
    per_seed = stratified_mean(table.T, strata, weighting)  # levels as rows, one column a seed
    return float(np.mean(per_seed))


def hierarchical_bootstrap(
    groups: np.ndarray | Sequence[np.ndarray],
    strata: Sequence[Hashable] | None = None,
    rng: np.random.Generator | None = None,
    reps: int = DEFAULT_RESAMPLES,
    weighting: str = "strata",
) -> np.ndarray:
    """Replicates of :func:`hierarchical_mean`: seeds resampled, then the levels within each stratum.

    ``groups``: one (seeds, levels) matrix, or a sequence of them (one per policy, the same levels,
    any number of seeds); ``strata``: one label per level (column). Each policy's seeds are drawn
    independently; the drawn levels are shared by every seed and policy, so a difference of two
    policies' replicates is paired over levels. Returns (reps,) for one matrix, (reps, policies) else.

    With few seeds the interval is too narrow: a resample of n seeds keeps (n - 1) / n of their
    variance and 3 seeds have only 10 distinct resamples; benchmark v2 asks for at least 5.
    """
    _check_weighting(weighting)
    matrices, single = _as_seed_level_matrices(groups)
    level_groups = _strata_rows(strata, matrices[0].shape[1], what="level")
    _check_reps(reps)
    rng = _generator(rng)
    seed_draws = [rng.integers(0, m.shape[0], size=(reps, m.shape[0])) for m in matrices]
    level_draws = [rng.integers(0, rows.size, size=(reps, rows.size)) for _, rows in level_groups]
    sizes = [rows.size for _, rows in level_groups]
    out = np.empty((reps, len(matrices)), dtype=np.float64)
    for g, matrix in enumerate(matrices):
        stratum_sums = []  # per stratum: (seeds, reps) sums over the drawn levels of every seed
        for (_, rows), draws in zip(level_groups, level_draws):
            stratum = np.ascontiguousarray(matrix[:, rows])
            sums = np.empty((matrix.shape[0], reps), dtype=np.float64)
            block = max(1, _BLOCK_ELEMENTS // stratum.size)
            for start in range(0, reps, block):
                sums[:, start : start + block] = stratum[:, draws[start : start + block]].sum(axis=2)
            stratum_sums.append(sums)
        per_seed = _weighted(stratum_sums, sizes, weighting)  # (seeds, reps)
        out[:, g] = per_seed[seed_draws[g], np.arange(reps)[:, None]].mean(axis=1)
    return out[:, 0] if single else out


def hierarchical_interval(
    matrix: np.ndarray,
    strata: Sequence[Hashable] | None = None,
    rng: np.random.Generator | None = None,
    reps: int = DEFAULT_RESAMPLES,
    confidence: float = 0.95,
    weighting: str = "strata",
) -> Interval:
    """:func:`hierarchical_mean` of one (seeds, levels) matrix with its hierarchical-bootstrap percentile interval."""
    _check_confidence(confidence)
    matrix = np.asarray(matrix, dtype=np.float64)
    replicates = hierarchical_bootstrap(matrix, strata, rng, reps, weighting)
    return percentile_interval(hierarchical_mean(matrix, strata, weighting), replicates, confidence)


def hierarchical_difference_interval(
    matrix_a: np.ndarray,
    matrix_b: np.ndarray,
    strata: Sequence[Hashable] | None = None,
    rng: np.random.Generator | None = None,
    reps: int = DEFAULT_RESAMPLES,
    confidence: float = 0.95,
    weighting: str = "strata",
) -> Interval:
    """A - B of two policies' (seeds, levels) matrices on the same levels: seeds resampled per policy, levels paired."""
    _check_confidence(confidence)
    replicates = hierarchical_bootstrap([matrix_a, matrix_b], strata, rng, reps, weighting)
    estimate = hierarchical_mean(matrix_a, strata, weighting) - hierarchical_mean(matrix_b, strata, weighting)
    return percentile_interval(estimate, replicates[:, 0] - replicates[:, 1], confidence)
