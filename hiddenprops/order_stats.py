"""Median (of samples or of each row) and percentile through ``np.partition``.

They give what ``np.median`` and ``np.percentile`` (linear method) give, without numpy 2's
first-call import of ``numpy.ma`` (about 10 ms of every ``measure`` worker's start, where a batch
of 100 recordings takes 0.6 s); ``tests/test_order_stats.py`` checks them against numpy.
"""

from __future__ import annotations

import numpy as np


def row_medians(rows: np.ndarray) -> np.ndarray:
    """Median of each row of the 2-D ``rows`` (``np.median(rows, axis=1)`` for finite values):
    the middle order statistic, or the mean of the two middle ones, found by ``np.partition``
    along the rows (fastest when each row is contiguous in memory)."""
    n = rows.shape[1]
    if n == 0:
        raise ValueError("median of no values")
    half = n // 2
    if n % 2:
        return np.partition(rows, half, axis=1)[:, half]
    part = np.partition(rows, (half - 1, half), axis=1)
    return (part[:, half - 1] + part[:, half]) / 2.0


def median(a) -> float:
    """Median of the values of ``a`` (any shape, flattened); NaN if one of them is NaN."""
    x = np.asarray(a, dtype=float).ravel()
    if np.isnan(x).any():
        return float("nan")
    return float(row_medians(x[None, :])[0])


def percentile(a, q: float) -> float:
    """The ``q``-th percentile (0-100) of the values of ``a``, interpolated linearly between order
    statistics as ``np.percentile``'s default method does."""
    x = np.asarray(a, dtype=float).ravel()
    n = len(x)
    if n == 0:
        raise ValueError("percentile of no values")
    if not 0 <= q <= 100:
        raise ValueError(f"percentile must be in [0, 100], got {q}")
    index = q / 100.0 * (n - 1)
    lo = int(np.floor(index))
    hi = min(lo + 1, n - 1)
    part = np.partition(x, (lo, hi) if hi != lo else lo)
    if np.isnan(part[-1]):
        return float("nan")
    a0, a1, t = part[lo], part[hi], index - lo
    # numpy's lerp: from the nearer end, so that t = 0 and t = 1 give the order statistics exactly
    return float(a0 + (a1 - a0) * t if t < 0.5 else a1 - (a1 - a0) * (1 - t))


def distinct(values) -> list:
    """The distinct values of a 1-D array, ascending (``np.unique(values).tolist()``, which also
    imports numpy.ma on its first call)."""
    s = np.sort(np.asarray(values).ravel())
    return s[np.concatenate(([True], s[1:] != s[:-1]))].tolist() if len(s) else []


def uniform_indices(seed: int, shape: tuple[int, ...], n: int) -> np.ndarray:
    """Reproducible pseudo-random integers in [0, n) of ``shape``: SplitMix64 (Steele, Lea and
    Flood 2014) of a counter, which is what numpy's own generators use to expand a seed.  For a
    resampling bootstrap that draws a few thousand indices per recording, without importing
    numpy.random (about 10 ms of every ``measure`` worker's start).  Modulo bias is below n / 2^64."""
    if n <= 0:
        raise ValueError("uniform_indices needs n >= 1")
    size = int(np.prod(shape)) if shape else 1
    x = (np.arange(1, size + 1, dtype=np.uint64) + np.uint64(seed & 0xFFFFFFFFFFFFFFFF)) \
        * np.uint64(0x9E3779B97F4A7C15)
    x ^= x >> np.uint64(30)
    x *= np.uint64(0xBF58476D1CE4E5B9)
    x ^= x >> np.uint64(27)
    x *= np.uint64(0x94D049BB133111EB)
    x ^= x >> np.uint64(31)
    return (x % np.uint64(n)).astype(np.int64).reshape(shape)
