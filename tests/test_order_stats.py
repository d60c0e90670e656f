"""hiddenprops.order_stats against numpy's median and percentile on random samples."""

import numpy as np
import pytest

from hiddenprops.order_stats import median, percentile, row_medians


@pytest.mark.parametrize("n", [1, 2, 3, 4, 7, 10, 101, 1000])
def test_median_is_numpys(n):
    rng = np.random.default_rng(n)
    for x in (rng.normal(size=n), rng.integers(0, 5, n).astype(float), rng.exponential(size=(n, 1))):
        assert median(x) == float(np.median(x))


@pytest.mark.parametrize("n", [1, 2, 5, 64, 999])
@pytest.mark.parametrize("q", [0, 5, 10, 25, 50, 73.3, 100])
def test_percentile_is_numpys(n, q):
    rng = np.random.default_rng(n)
    x = rng.lognormal(size=n)
    assert percentile(x, q) == pytest.approx(float(np.percentile(x, q)), rel=1e-15, abs=0)


def test_nan_and_empty_and_bad_q():
    assert np.isnan(median([1.0, np.nan, 2.0])) and np.isnan(percentile([np.nan, 1.0], 50))
    with pytest.raises(ValueError):
        median([])
    with pytest.raises(ValueError):
        percentile([1.0], 101)


def test_distinct_is_numpys_unique():
    from hiddenprops.order_stats import distinct

    rng = np.random.default_rng(3)
    for n in (0, 1, 9, 500):
        a = rng.integers(0, 40, n)
        assert distinct(a) == np.unique(a).tolist()


def test_uniform_indices_are_uniform_reproducible_and_in_range():
    from hiddenprops.order_stats import uniform_indices

    a = uniform_indices(0, (200, 50), 7)
    assert a.shape == (200, 50) and a.min() == 0 and a.max() == 6
    np.testing.assert_array_equal(a, uniform_indices(0, (200, 50), 7))
    assert not np.array_equal(a, uniform_indices(1, (200, 50), 7))
    # chi-square of 10,000 draws over 7 cells: 6 degrees of freedom, 99.9th percentile 22.5
    counts = np.bincount(a.ravel(), minlength=7)
    assert ((counts - 10_000 / 7) ** 2 / (10_000 / 7)).sum() < 22.5
    # neighbouring draws are not correlated (lag-1 correlation of 10,000 draws: sd 0.01)
    x = uniform_indices(5, (10_000,), 1000).astype(float)
    assert abs(np.corrcoef(x[:-1], x[1:])[0, 1]) < 0.04


@pytest.mark.parametrize("n", [1, 2, 7, 190])
def test_row_medians_are_numpys(n):
    rows = np.random.default_rng(n).exponential(size=(5, n))
    np.testing.assert_array_equal(row_medians(rows), np.median(rows, axis=1))
