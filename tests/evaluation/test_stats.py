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
    assert stats.probability_of_improvement(same, same) == pytest.approx(
        float(metrics.probability_of_improvement(same, same))
    )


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


# --- one generator --------------------------------------------------------------------------------


def test_wilson_of_eight_of_eight() -> None:
    # k = n: the lower end is n / (n + z^2) = 8 / 11.8414588 = 0.6756 (the upper end stays at 1).
    interval = stats.wilson_interval(8, 8)
    assert interval.low == pytest.approx(8.0 / (8.0 + 1.959963985**2), abs=1e-9)
    assert round(interval.low, 3) == 0.676 and interval.high == 1.0


def test_bootstrap_rng_is_the_default_seed_and_none_means_it() -> None:
    assert stats.DEFAULT_SEED == 20240601
    expected = np.random.default_rng(20240601).integers(0, 1000, size=8)
    assert np.array_equal(stats.bootstrap_rng().integers(0, 1000, size=8), expected)
    values = np.arange(10.0)
    assert np.array_equal(
        stats.stratified_bootstrap(values, reps=50), stats.stratified_bootstrap(values, None, stats.bootstrap_rng(), 50)
    )


@pytest.mark.parametrize("seed", [-1, 1.5, True, "1"])
def test_bootstrap_rng_rejects_bad_seeds(seed: object) -> None:
    with pytest.raises(ValueError, match="seed must be a non-negative integer"):
        stats.bootstrap_rng(seed)  # type: ignore[arg-type]


def test_a_seed_instead_of_a_generator_is_refused() -> None:
    with pytest.raises(TypeError, match="numpy.random.Generator"):
        stats.stratified_bootstrap(np.arange(3.0), rng=7)  # type: ignore[arg-type]


# --- levels with strata ---------------------------------------------------------------------------


def test_stratified_bootstrap_resamples_within_strata() -> None:
    # Stratum "a" holds only 0, stratum "b" only 1: every replicate keeps 3 rows of a and 1 of b.
    values = np.array([0.0, 1.0, 0.0, 0.0])
    strata = ["a", "b", "a", "a"]
    by_strata = stats.stratified_bootstrap(values, strata, stats.bootstrap_rng(), 500)
    by_rows = stats.stratified_bootstrap(values, strata, stats.bootstrap_rng(), 500, weighting="rows")
    assert by_strata.shape == by_rows.shape == (500,)
    assert np.all(by_strata == 0.5)  # each stratum once: (0 + 1) / 2
    assert np.all(by_rows == 0.25)  # every row once: 1 / 4
    assert stats.stratified_mean(values, strata) == 0.5
    assert stats.stratified_mean(values, strata, weighting="rows") == 0.25


def test_stratified_bootstrap_draws_one_stratum_after_another_in_sorted_order() -> None:
    # The documented draw order, on which the committed board's intervals depend.
    rng = np.random.default_rng(3)
    values = rng.random((9, 2))
    strata = ["z", "a", "z", "m", "a", "a", "z", "m", "z"]
    ours = stats.stratified_bootstrap(values, strata, np.random.default_rng(5), 400)
    manual = np.random.default_rng(5)
    total = np.zeros((400, 2))
    for label in ("a", "m", "z"):
        rows = values[[i for i, s in enumerate(strata) if s == label]]
        draws = manual.integers(0, len(rows), size=(400, len(rows)))
        total += rows[draws].mean(axis=1)
    assert ours.shape == (400, 2)
    assert np.allclose(ours, total / 3, rtol=0, atol=1e-15)


def test_columns_share_the_drawn_levels() -> None:
    # Column 1 is column 0 plus 0.1 on every level: paired draws keep the gap in every replicate.
    base = np.random.default_rng(0).random(30)
    replicates = stats.stratified_bootstrap(np.column_stack([base, base + 0.1]), reps=300)
    assert np.allclose(replicates[:, 1] - replicates[:, 0], 0.1, rtol=0, atol=1e-12)
    assert np.ptp(replicates[:, 0]) > 0.05  # while each column alone varies


def test_paired_difference_of_identical_rows_is_exactly_zero() -> None:
    values = np.random.default_rng(1).random(40)
    strata = ["a"] * 25 + ["b"] * 15
    interval = stats.paired_difference_interval(values, values.copy(), strata, reps=1000)
    assert (interval.estimate, interval.low, interval.high) == (0.0, 0.0, 0.0)


def test_paired_difference_interval_is_the_interval_of_the_differences() -> None:
    a = np.array([1.0, 1.0, 0.0, 1.0, 1.0, 0.0])
    b = np.array([1.0, 0.0, 0.0, 0.0, 1.0, 0.0])
    interval = stats.paired_difference_interval(a, b, rng=stats.bootstrap_rng(2), reps=4000)
    direct = stats.stratified_interval(a - b, rng=stats.bootstrap_rng(2), reps=4000)
    assert interval == direct
    assert interval.estimate == pytest.approx(2.0 / 6.0)
    # The differences are (0, 1, 0, 1, 0, 0): a resample's mean lies on k / 6.
    assert 0.0 <= interval.low < interval.estimate < interval.high <= 5.0 / 6.0


def test_level_bootstrap_covers_a_known_mean() -> None:
    # Two families, 40 easy levels (success probability 0.2) and 20 hard ones (0.7): each family once,
    # the true mean is 0.45. Over 200 independent samples the number of 95 % intervals covering it has
    # a binomial standard deviation of sqrt(200 x 0.95 x 0.05) = 3.1 around 190; the percentile bootstrap
    # of a mean of Bernoulli draws covers a little less than nominal (its variance is (n - 1) / n of the
    # true one, and the means are discrete: 186 and 187 of 200 measured with two sample seeds). So
    # [180, 198], -3.2 / +2.6 standard deviations of the nominal count, admits sampling noise and that
    # known shortfall, and fails the wrong weighting: pooling the rows covers 129-140 of 200 here.
    truth = 0.45
    strata = ["easy"] * 40 + ["hard"] * 20
    rng = np.random.default_rng(12)
    covered = pooled = 0
    for trial in range(200):
        values = np.concatenate([rng.random(40) < 0.2, rng.random(20) < 0.7]).astype(float)
        interval = stats.stratified_interval(values, strata, stats.bootstrap_rng(trial), reps=2000)
        covered += interval.low <= truth <= interval.high
        rows = stats.stratified_interval(values, strata, stats.bootstrap_rng(trial), reps=2000, weighting="rows")
        pooled += rows.low <= truth <= rows.high
    assert 180 <= covered <= 198, covered
    assert pooled < 180, pooled


@pytest.mark.parametrize(
    ("values", "strata", "message"),
    [
        (np.zeros((2, 2, 2)), None, r"\(rows,\) or \(rows, columns\)"),
        (np.zeros(0), None, "empty"),
        (np.zeros((3, 0)), None, "empty"),
        (np.array([0.0, np.nan]), None, "NaN"),
        (np.zeros(3), ["a", "b"], "2 labels for 3 rows"),
        (np.zeros(2), ["a", 1], "sortable"),
        (np.zeros(2), [["a"], ["b"]], "hashable"),
    ],
)
def test_stratified_bootstrap_rejects_bad_input(values: np.ndarray, strata: list | None, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        stats.stratified_bootstrap(values, strata, reps=10)


def test_bad_reps_weighting_and_pairs_are_refused() -> None:
    with pytest.raises(ValueError, match="reps must be an integer >= 1, got 0"):
        stats.stratified_bootstrap(np.zeros(3), reps=0)
    with pytest.raises(ValueError, match="weighting must be one of"):
        stats.stratified_bootstrap(np.zeros(3), weighting="cells")
    with pytest.raises(ValueError, match="one length"):
        stats.paired_difference_interval(np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match="1-D"):
        stats.stratified_interval(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="replicates must be a non-empty 1-D array"):
        stats.percentile_interval(0.0, np.zeros(0))


# --- seeds x levels (hierarchical) ----------------------------------------------------------------


def _seed_dominated(seeds: int = 5, levels: int = 40) -> tuple[np.ndarray, list[str]]:
    """Scores whose seeds differ by far more than their levels: offsets sd 0.2, level noise sd 0.02."""
    rng = np.random.default_rng(21)
    matrix = 0.5 + rng.normal(0.0, 0.2, size=(seeds, 1)) + rng.normal(0.0, 0.02, size=(seeds, levels))
    return matrix, ["a"] * (levels // 2) + ["b"] * (levels - levels // 2)


def test_hierarchical_interval_widens_when_seeds_differ() -> None:
    matrix, strata = _seed_dominated()
    hierarchical = stats.hierarchical_interval(matrix, strata, reps=4000)
    flat = stats.stratified_interval(matrix.mean(axis=0), strata, reps=4000)  # seeds averaged first
    assert hierarchical.estimate == pytest.approx(flat.estimate, abs=1e-12)
    # Flat: level noise 0.02 / sqrt(5 seeds x 40 levels) -> width about 3.9 x 0.0014 = 0.006 (0.004 here).
    # Hierarchical: five seed offsets (sample sd 0.29 here) -> about 3.9 x 0.29 / sqrt(5) = 0.5 (0.42 here).
    assert flat.high - flat.low < 0.02
    assert hierarchical.high - hierarchical.low > 0.15
    assert hierarchical.low <= flat.low and flat.high <= hierarchical.high


def test_hierarchical_bootstrap_is_the_two_stage_resample_written_out() -> None:
    # One replicate at a time: draw each policy's seeds, then each stratum's levels (shared), average.
    rng = np.random.default_rng(8)
    groups = [rng.random((3, 7)), rng.random((2, 7))]
    strata = ["b", "a", "b", "a", "a", "c", "b"]
    ours = stats.hierarchical_bootstrap(groups, strata, np.random.default_rng(2), 50)
    manual = np.random.default_rng(2)
    seed_draws = [manual.integers(0, g.shape[0], size=(50, g.shape[0])) for g in groups]
    columns = {label: [i for i, s in enumerate(strata) if s == label] for label in ("a", "b", "c")}
    level_draws = {label: manual.integers(0, len(cols), size=(50, len(cols))) for label, cols in columns.items()}
    for r in range(50):
        for g, matrix in enumerate(groups):
            seeds = matrix[seed_draws[g][r]]
            per_stratum = [seeds[:, np.array(columns[k])[level_draws[k][r]]].mean() for k in ("a", "b", "c")]
            assert ours[r, g] == pytest.approx(np.mean(per_stratum), abs=1e-12)


def test_hierarchical_with_one_seed_is_the_level_bootstrap_after_the_seed_draw() -> None:
    row = np.random.default_rng(4).random(12)
    strata = ["x", "y", "z"] * 4
    ours = stats.hierarchical_bootstrap(row[None, :], strata, np.random.default_rng(9), 300)
    manual = np.random.default_rng(9)
    manual.integers(0, 1, size=(300, 1))  # the seed draw comes first (documented order)
    expected = stats.stratified_bootstrap(row, strata, manual, 300)
    assert np.allclose(ours, expected, rtol=0, atol=1e-15)


def test_hierarchical_difference_is_paired_over_levels() -> None:
    # Every level has its own difficulty, shared by both policies; policy A is 0.1 better everywhere and
    # the seeds of each policy agree: the levels' difficulty cancels and the difference is a point.
    difficulty = np.random.default_rng(6).random(24)
    a = np.tile(difficulty + 0.1, (3, 1))
    b = np.tile(difficulty, (4, 1))
    interval = stats.hierarchical_difference_interval(a, b, ["p", "q"] * 12, reps=2000)
    assert interval.estimate == pytest.approx(0.1)
    assert interval.low == pytest.approx(0.1, abs=1e-12) and interval.high == pytest.approx(0.1, abs=1e-12)
    # Seeds are resampled per policy: two seeds far apart make the difference uncertain.
    spread = np.vstack([b[0] - 0.2, b[0] + 0.2])
    wide = stats.hierarchical_difference_interval(a, spread, ["p", "q"] * 12, reps=2000)
    assert wide.low < 0.0 and wide.high > 0.15


def test_hierarchical_bootstrap_shapes_and_determinism() -> None:
    matrix, strata = _seed_dominated(4, 10)
    one = stats.hierarchical_bootstrap(matrix, strata, reps=200)
    assert one.shape == (200,)
    assert np.array_equal(one, stats.hierarchical_bootstrap(matrix, strata, stats.bootstrap_rng(), 200))
    assert not np.array_equal(one, stats.hierarchical_bootstrap(matrix, strata, stats.bootstrap_rng(1), 200))
    two = stats.hierarchical_bootstrap([matrix, matrix[:2]], strata, reps=200)
    assert two.shape == (200, 2)
    assert stats.hierarchical_mean(matrix, strata) == pytest.approx(matrix.mean(), abs=1e-12)  # equal strata


@pytest.mark.parametrize(
    ("groups", "message"),
    [
        ([], "no \\(seeds, levels\\) matrix"),
        ([np.zeros(3)], "matrix 0 must be \\(seeds, levels\\)"),
        ([np.zeros((2, 3)), np.zeros((2, 4))], "same levels"),
        ([np.array([[0.0, np.nan]])], "NaN"),
        ([np.zeros((0, 3))], "matrix 0 must be"),
    ],
)
def test_hierarchical_bootstrap_rejects_bad_input(groups: list, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        stats.hierarchical_bootstrap(groups, reps=10)


def test_the_statistics_exported_by_crawler_gym_evaluation_resolve() -> None:
    # `from crawler_gym.evaluation import *` failed while the exports named a function stats no longer has.
    from crawler_gym import evaluation

    names = [name for name, module in evaluation._EXPORTS.items() if module == "stats"]
    assert {"wilson_interval", "iqm_interval", "bootstrap_rng", "hierarchical_interval"} <= set(names)
    for name in names:
        assert getattr(evaluation, name) is getattr(stats, name)
