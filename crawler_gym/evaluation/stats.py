"""Statistics for the leaderboard: Wilson intervals, IQM, stratified bootstrap, P(improvement).

The aggregate estimators follow rliable (Agarwal et al., "Deep RL at the Edge of the Statistical
Precipice", NeurIPS 2021) and are checked against the ``rliable`` package in the tests:

* scores are a matrix ``(num_runs, num_tasks)``; a *run* is one independent training seed of a
  policy, a *task* one cell of the benchmark (here a family, or a family x difficulty bucket);
* the IQM is the 25 % trimmed mean over all entries of that matrix;
* the stratified bootstrap resamples runs with replacement independently within each task
  (rliable's ``StratifiedBootstrap``, ``task_bootstrap=False``) and reports the percentile interval;
* the probability of improvement P(X > Y) is the Mann-Whitney U statistic of each task divided
  by ``n_x * n_y`` (ties count one half), averaged over tasks; its interval resamples the runs of
  X and of Y independently within each task (rliable's ``StratifiedIndependentBootstrap``).

Unlike rliable (which draws from NumPy's global state), every resampling here takes an explicit
``np.random.Generator``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.stats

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


def _percentile_interval(estimate: float, replicates: np.ndarray, confidence: float) -> Interval:
    alpha = (1.0 - confidence) / 2.0
    low, high = np.percentile(replicates, [100.0 * alpha, 100.0 * (1.0 - alpha)])
    return Interval(float(estimate), float(low), float(high))


def stratified_bootstrap_replicates(
    scores: np.ndarray,
    statistic: Callable[[np.ndarray], np.ndarray],
    rng: np.random.Generator,
    reps: int = 50_000,
) -> np.ndarray:
    """Bootstrap replicates of ``statistic`` resampling runs within each task.

    ``statistic`` maps a (reps_block, runs, tasks) stack of resampled matrices to one value per
    resampled matrix.
    """
    matrix = _as_score_matrix(scores)
    if reps < 1:
        raise ValueError(f"reps must be >= 1, got {reps}")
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
    rng: np.random.Generator,
    reps: int = 50_000,
    confidence: float = 0.95,
) -> Interval:
    """IQM with rliable's stratified-bootstrap percentile interval (runs resampled per task).

    With a single run every resample is the original matrix and the interval is a point: the
    uncertainty over training seeds cannot be estimated from one seed.
    """
    return _stratified_interval(scores, iqm(scores), iqm_of_stack, rng, reps, confidence)


def mean_of_stack(samples: np.ndarray) -> np.ndarray:
    """Mean of each matrix of a (reps, runs, tasks) stack."""
    return np.asarray(samples, dtype=np.float64).reshape(samples.shape[0], -1).mean(axis=1)


def mean_interval(
    scores: np.ndarray,
    rng: np.random.Generator,
    reps: int = 50_000,
    confidence: float = 0.95,
) -> Interval:
    """Mean over a (runs, tasks) matrix with the stratified-bootstrap percentile interval (as :func:`iqm_interval`)."""
    return _stratified_interval(scores, float(_as_score_matrix(scores).mean()), mean_of_stack, rng, reps, confidence)


def _stratified_interval(
    scores: np.ndarray,
    estimate: float,
    statistic: Callable[[np.ndarray], np.ndarray],
    rng: np.random.Generator,
    reps: int,
    confidence: float,
) -> Interval:
    _check_confidence(confidence)
    replicates = stratified_bootstrap_replicates(scores, statistic, rng, reps)
    return _percentile_interval(estimate, replicates, confidence)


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
    rng: np.random.Generator,
    reps: int = 10_000,
    confidence: float = 0.95,
) -> Interval:
    """P(X > Y) with a percentile interval, runs of X and Y resampled independently per task."""
    _check_confidence(confidence)
    x = _as_score_matrix(scores_x, "scores_x")
    y = _as_score_matrix(scores_y, "scores_y")
    estimate = probability_of_improvement(x, y)
    if reps < 1:
        raise ValueError(f"reps must be >= 1, got {reps}")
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
    return _percentile_interval(estimate, replicates, confidence)
