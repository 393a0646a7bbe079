"""Statistics against hand-computed values, statsmodels and the rliable package."""

from __future__ import annotations

import functools
import importlib
import importlib.util
import sys
import types

import numpy as np
import pytest

from crawler_gym.evaluation import stats


@functools.cache
def _import_rliable_library() -> types.ModuleType:
    """Import ``rliable.library``, working around arch 7.2 failing to import under pandas 3.

    ``import arch`` runs ``arch/__init__``, which imports ``arch.univariate`` and dies on a changed
    pandas decorator signature; rliable needs only ``arch.bootstrap``, which does not touch it. So
    when the plain import fails, ``arch`` is registered as a bare package (no ``__init__`` run)
    and ``arch.bootstrap`` loads from the real files.
    """
    if importlib.util.find_spec("rliable") is None or importlib.util.find_spec("arch") is None:
        pytest.skip("rliable and its bootstrap backend arch are not installed")
    try:
        return importlib.import_module("rliable.library")
    except TypeError:
        for name in [m for m in sys.modules if m == "arch" or m.startswith("arch.") or m == "rliable.library"]:
            del sys.modules[name]
        spec = importlib.util.find_spec("arch")
        assert spec is not None and spec.submodule_search_locations
        shell = types.ModuleType("arch")
        shell.__path__ = list(spec.submodule_search_locations)  # type: ignore[attr-defined]
        sys.modules["arch"] = shell
        return importlib.import_module("rliable.library")


# --- Wilson --------------------------------------------------------------------------------------


def test_wilson_hand_computed() -> None:
    # 8 of 10, z = 1.9599640, z^2 = 3.8414588: centre = (0.8 + z^2/20) / (1 + z^2/10)
    # = 0.9920729 / 1.3841459 = 0.7167402; half = z / (1 + z^2/10) * sqrt(0.016 + z^2/400)
    # = 1.4160054 * 0.1600114 = 0.2265777 (the textbook value is 0.4902 to 0.9433).
    interval = stats.wilson_interval(8, 10)
    assert interval.estimate == pytest.approx(0.8)
    assert interval.low == pytest.approx(0.7167402 - 0.2265777, abs=2e-7)
    assert interval.high == pytest.approx(0.7167402 + 0.2265777, abs=2e-7)
    # 0 of 10: the interval starts at 0 exactly and reaches (z^2/n) / (1 + z^2/n) = 0.3841459 / 1.3841459.
    zero = stats.wilson_interval(0, 10)
    assert zero.low == pytest.approx(0.0, abs=1e-12)
    assert zero.high == pytest.approx(0.3841459 / 1.3841459, abs=1e-7)
    # Symmetry: k of n mirrors n - k of n.
    full = stats.wilson_interval(10, 10)
    assert full.low == pytest.approx(1.0 - zero.high, abs=1e-12)
    assert full.high == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize(("k", "n"), [(0, 1), (1, 1), (3, 7), (17, 20), (50, 100), (1, 480), (999, 1000)])
@pytest.mark.parametrize("confidence", [0.9, 0.95, 0.99])
def test_wilson_matches_statsmodels(k: int, n: int, confidence: float) -> None:
    proportion = pytest.importorskip("statsmodels.stats.proportion")
    low, high = proportion.proportion_confint(k, n, alpha=1.0 - confidence, method="wilson")
    interval = stats.wilson_interval(k, n, confidence)
    assert interval.low == pytest.approx(low, abs=1e-10)
    assert interval.high == pytest.approx(high, abs=1e-10)


@pytest.mark.parametrize("n", [1, 2, 3, 7, 10, 13, 20, 49, 100, 480])
def test_wilson_holds_the_estimate_at_the_ends(n: int) -> None:
    for k in (0, n):
        interval = stats.wilson_interval(k, n)
        assert 0.0 <= interval.low <= interval.estimate <= interval.high <= 1.0


@pytest.mark.parametrize(("k", "n", "message"), [(3, 0, "trials"), (-1, 5, "successes"), (6, 5, "successes")])
def test_wilson_rejects_bad_counts(k: int, n: int, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        stats.wilson_interval(k, n)


def test_wilson_rejects_bad_confidence() -> None:
    with pytest.raises(ValueError, match="confidence"):
        stats.wilson_interval(1, 2, confidence=1.0)


# --- IQM and bootstrap ---------------------------------------------------------------------------


def test_iqm_hand_computed() -> None:
    # 8 entries: trimming 25 % drops the two lowest (0, 1) and the two highest (10, 100).
    scores = np.array([[0.0, 1.0, 2.0, 3.0], [4.0, 5.0, 10.0, 100.0]])
    assert stats.iqm(scores) == pytest.approx((2.0 + 3.0 + 4.0 + 5.0) / 4.0)


def test_iqm_matches_rliable() -> None:
    metrics = pytest.importorskip("rliable.metrics")
    scores = np.random.default_rng(3).normal(size=(7, 5))
    assert stats.iqm(scores) == pytest.approx(float(metrics.aggregate_iqm(scores)), abs=1e-12)


def test_iqm_rejects_nan_and_bad_shape() -> None:
    with pytest.raises(ValueError, match="NaN"):
        stats.iqm(np.array([[0.0, np.nan]]))
    with pytest.raises(ValueError, match="matrix"):
        stats.iqm(np.zeros(4))


def test_bootstrap_resamples_runs_within_each_task() -> None:
    # Task 0 holds only values < 10, task 1 only values >= 100: a stratified resample must keep
    # exactly 3 entries of each task, whatever runs it draws.
    scores = np.array([[1.0, 100.0], [2.0, 200.0], [3.0, 300.0]])
    seen: list[np.ndarray] = []

    def record(stack: np.ndarray) -> np.ndarray:
        seen.append(stack.copy())
        return stack.mean(axis=(1, 2))

    stats.stratified_bootstrap_replicates(scores, record, np.random.default_rng(0), reps=500)
    stack = np.concatenate(seen)
    assert stack.shape == (500, 3, 2)
    assert np.all(np.isin(stack[:, :, 0], scores[:, 0]))
    assert np.all(np.isin(stack[:, :, 1], scores[:, 1]))
    # Runs are drawn independently per task (not one run index for the whole row).
    run_of_task0 = np.searchsorted(scores[:, 0], stack[:, :, 0])
    run_of_task1 = np.searchsorted(scores[:, 1], stack[:, :, 1])
    assert np.mean(run_of_task0 != run_of_task1) > 0.5


def test_bootstrap_is_seeded() -> None:
    scores = np.random.default_rng(1).random((5, 4))
    a = stats.iqm_interval(scores, np.random.default_rng(42), reps=2000)
    b = stats.iqm_interval(scores, np.random.default_rng(42), reps=2000)
    c = stats.iqm_interval(scores, np.random.default_rng(43), reps=2000)
    assert (a.low, a.high) == (b.low, b.high)
    assert (a.low, a.high) != (c.low, c.high)


def test_single_run_interval_is_a_point() -> None:
    scores = np.array([[0.2, 0.5, 0.9, 0.4]])
    interval = stats.iqm_interval(scores, np.random.default_rng(0), reps=100)
    assert interval.low == interval.high == pytest.approx(interval.estimate)


@pytest.mark.slow  # rliable loops over replicates in Python (~7-13 s)
def test_iqm_interval_matches_rliable() -> None:
    rly = _import_rliable_library()
    from rliable import metrics

    # Tasks on different levels (offsets 0, 1, 2, 3) so that a scheme mixing tasks is visibly wrong.
    scores = np.arange(4.0)[None, :] + np.random.default_rng(7).random((5, 4))
    reps = 20_000
    # rliable draws from NumPy's global legacy state (np.random.choice); seeding it is the only way
    # to make that side reproducible.
    np.random.seed(0)
    point, intervals = rly.get_interval_estimates(
        {"x": scores}, lambda s: np.array([metrics.aggregate_iqm(s)]), reps=reps
    )
    ours = stats.iqm_interval(scores, np.random.default_rng(0), reps=reps)
    assert ours.estimate == pytest.approx(float(point["x"][0]), abs=1e-12)
    # Two independent Monte Carlo estimates of the same percentiles: with 20,000 replicates and a
    # bootstrap spread of about 0.1 here, each end's Monte Carlo error is about 0.002, so 0.01 is
    # > 3 standard errors of the difference, while pooling entries across tasks moves the ends by
    # several tenths on this matrix (checked below).
    assert ours.low == pytest.approx(float(intervals["x"][0, 0]), abs=0.01)
    assert ours.high == pytest.approx(float(intervals["x"][1, 0]), abs=0.01)
    pooled = _pooled_bootstrap_interval(scores, np.random.default_rng(0), reps)
    assert abs(pooled[0] - ours.low) > 0.1 and abs(pooled[1] - ours.high) > 0.1


def _pooled_bootstrap_interval(scores: np.ndarray, rng: np.random.Generator, reps: int) -> tuple[float, float]:
    """A wrong scheme (entries pooled across tasks) that the tolerance above must tell apart."""
    flat = scores.ravel()
    samples = flat[rng.integers(0, flat.size, size=(reps, flat.size))]
    values = stats.iqm_of_stack(samples[:, None, :])
    low, high = np.percentile(values, [2.5, 97.5])
    return float(low), float(high)


# --- Probability of improvement ------------------------------------------------------------------


def test_probability_of_improvement_hand_computed() -> None:
    # Task 0: x = [1, 3], y = [2, 2]: pairs (1,2) lose, (3,2) win twice -> 2/4 = 0.5.
    # Task 1: x = [5, 5], y = [5, 4]: (5,5) ties twice (0.5 each), (5,4) wins twice -> 3/4.
    x = np.array([[1.0, 5.0], [3.0, 5.0]])
    y = np.array([[2.0, 5.0], [2.0, 4.0]])
    assert stats.probability_of_improvement(x, y) == pytest.approx((0.5 + 0.75) / 2.0)
    assert stats.probability_of_improvement(y, x) == pytest.approx(1.0 - (0.5 + 0.75) / 2.0)


def test_probability_of_improvement_matches_rliable() -> None:
    metrics = pytest.importorskip("rliable.metrics")
    rng = np.random.default_rng(11)
    x = rng.normal(0.3, 1.0, size=(6, 5))
    y = rng.normal(0.0, 1.0, size=(4, 5))
    y[:, 2] = np.round(y[:, 2])  # some ties
    x[:, 2] = np.round(x[:, 2])
    expected = float(metrics.probability_of_improvement(x, y))
    assert stats.probability_of_improvement(x, y) == pytest.approx(expected, abs=1e-12)
    same = rng.random((3, 2))
    assert stats.probability_of_improvement(same, same) == pytest.approx(float(metrics.probability_of_improvement(same, same)))


@pytest.mark.slow  # rliable loops over replicates in Python (~7-13 s)
def test_probability_of_improvement_interval_matches_rliable() -> None:
    rly = _import_rliable_library()
    from rliable import metrics

    rng = np.random.default_rng(5)
    x = rng.normal(0.5, 1.0, size=(5, 3))
    y = rng.normal(0.0, 1.0, size=(4, 3))
    reps = 2000
    np.random.seed(1)
    point, intervals = rly.get_interval_estimates({"xy": [x, y]}, metrics.probability_of_improvement, reps=reps)
    ours = stats.probability_of_improvement_interval(x, y, np.random.default_rng(1), reps=reps)
    assert ours.estimate == pytest.approx(float(point["xy"]), abs=1e-12)
    # P(improvement) moves in steps of 1/(5*4*3) = 0.0167; over 20 seeds of our bootstrap with
    # 2,000 replicates each end stayed within one such step (sd 0.5 step), so allow two.
    assert ours.low == pytest.approx(float(np.ravel(intervals["xy"])[0]), abs=2.0 / 60.0)
    assert ours.high == pytest.approx(float(np.ravel(intervals["xy"])[1]), abs=2.0 / 60.0)
    assert ours.low < ours.estimate < ours.high


def test_probability_of_improvement_rejects_mismatched_tasks() -> None:
    with pytest.raises(ValueError, match="same tasks"):
        stats.probability_of_improvement(np.zeros((2, 3)), np.zeros((2, 2)))


# --- Normalisation -------------------------------------------------------------------------------


def test_mean_interval_resamples_runs_within_tasks() -> None:
    scores = np.array([[0.2, 1.0], [0.4, 1.0], [0.9, 1.0]])
    interval = stats.mean_interval(scores, np.random.default_rng(0), reps=4000)
    assert interval.estimate == pytest.approx(scores.mean())
    # The second task never varies; the first resamples 3 runs of (0.2, 0.4, 0.9): extremes 0.2 and 0.9.
    assert (0.2 + 1.0) / 2 - 1e-12 <= interval.low < interval.estimate < interval.high <= (0.9 + 1.0) / 2 + 1e-12
    single = stats.mean_interval(scores[:1], np.random.default_rng(0), reps=100)
    assert single.low == single.high == pytest.approx(0.6)  # one seed: no seed uncertainty to estimate
