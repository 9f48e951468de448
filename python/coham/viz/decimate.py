"""Decimation that keeps every peak: the smallest and the largest sample of each bucket.

Thinning to every k-th sample drops most extrema (a 37.8 deg/s peak drawn as 36.75): a report
that is read for its peaks must not. Per bucket of consecutive samples this keeps the indices of
the minimum and the maximum, in time order, plus the first and last sample, so the drawn trace
has exactly the data's maximum and minimum in every bucket and thus over any zoom wider than a
bucket. NaN samples are skipped (a bucket of only NaN keeps its first sample, which draws a gap).
"""

from __future__ import annotations

import numpy as np


def minmax_indices(y: np.ndarray, max_points: int) -> np.ndarray:
    """Sorted indices of ``y`` to draw: all of them when ``y`` has at most ``max_points``
    samples, else the first, the last and each bucket's argmin and argmax (about
    ``max_points`` in all)."""
    y = np.asarray(y, dtype=float)
    n = y.size
    if n <= max_points or max_points < 4:
        return np.arange(n)
    buckets = max(1, (max_points - 2) // 2)
    edges = np.linspace(0, n, buckets + 1).astype(np.int64)
    width = int(np.max(np.diff(edges)))
    # Pad each bucket to the same width so one reshape finds every bucket's extrema at once.
    starts = edges[:-1]
    idx = starts[:, None] + np.arange(width)[None, :]
    valid = idx < edges[1:, None]
    idx = np.minimum(idx, n - 1)
    vals = y[idx]
    finite = valid & np.isfinite(vals)
    lo = np.where(finite, vals, np.inf).argmin(axis=1)
    hi = np.where(finite, vals, -np.inf).argmax(axis=1)
    rows = np.arange(buckets)
    keep = np.concatenate(([0, n - 1], idx[rows, lo], idx[rows, hi]))
    return np.unique(keep)


def minmax(x: np.ndarray, y: np.ndarray, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y)`` decimated by :func:`minmax_indices` of ``y``."""
    x, y = np.asarray(x), np.asarray(y)
    i = minmax_indices(y, max_points)
    return x[i], y[i]
