"""np.quantile, np.median and np.histogram's figures without their overhead (called
many times a frame on a few thousand values): the same steps, from partial sorts.

Plain numpy.
"""

from __future__ import annotations

import math

import numpy as np


def histogram_bins(values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Each value's histogram bin over ``edges`` as np.histogram counts it (half-open
    bins, the last one closed), shifted by one: 0 below the first edge, len(edges) above
    the last."""
    bins = np.digitize(values, edges)  # i where edges[i - 1] <= value < edges[i]
    bins[values == edges[-1]] = len(edges) - 1
    return bins


def histogram(bins: np.ndarray, count: int, weights: np.ndarray | None = None) -> np.ndarray:
    """np.histogram's counts (or sums of ``weights``) from ``histogram_bins`` (without
    its sort of the values), over ``count`` bins."""
    return np.bincount(bins, weights, minlength=count + 2)[1 : count + 1]


def quantile(values: np.ndarray, q: float) -> float:
    """np.quantile of a 1-D array without NaN (its default, linear method: the same
    steps, from a partial sort, without its overhead)."""
    n = len(values)
    virtual = (n - 1) * q
    below = math.floor(virtual)
    if virtual >= n - 1:
        return float(values.max())
    low, high = np.partition(values, (below, below + 1))[below : below + 2]
    gamma = virtual - below
    diff = high - low
    # As np.quantile's _lerp: from the nearer of the two.
    if gamma >= 0.5:
        return float(high - diff * (1 - gamma))
    return float(low + diff * gamma)


def median(values: np.ndarray) -> float:
    """np.median of a 1-D array without NaN (the same figure, without its overhead:
    called a few times per level)."""
    middle = len(values) // 2
    if len(values) % 2:
        return float(np.partition(values, middle)[middle])
    low, high = np.partition(values, (middle - 1, middle))[middle - 1 : middle + 1]
    return float((low + high) / 2)
