"""Order statistics of the start-up path: :func:`median` and :func:`percentile` of all the values
of an array, equal to ``np.median`` and ``np.percentile`` (linear method) to the last bit.

Why not numpy's: in numpy 2, ``np.median``, ``np.percentile`` and ``np.unique`` look for masked
arrays, which imports ``numpy.ma`` (about 13 ms, an eighth of what ``creature-puppet info FILE.bvh``
imports at best). Reading a BVH file (its unit and up axis) and calibrating a performer (height,
floor) need only these two numbers of small arrays, so they use the functions here.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["median", "percentile"]


def _sorted(values: np.ndarray) -> np.ndarray:
    v = np.sort(np.asarray(values, dtype=float), axis=None)
    if v.size == 0:
        raise ValueError("expected at least one value, got an empty array")
    return v


def median(values: np.ndarray) -> float:
    """The median of every value of ``values`` (any shape, at least one value), as
    ``np.median(values)``: the middle value, or the mean of the two middle ones; NaN if any
    value is NaN."""
    v = _sorted(values)
    if math.isnan(v[-1]):
        return math.nan
    n = v.size
    if n % 2:
        return float(v[n // 2])
    return float((v[n // 2 - 1] + v[n // 2]) / 2)


def percentile(values: np.ndarray, q: float) -> float:
    """The ``q``-th percentile (0 <= q <= 100) of every value of ``values`` (at least one), as
    ``np.percentile(values, q)``: linear interpolation between the two nearest order statistics;
    NaN if any value is NaN."""
    if not 0.0 <= q <= 100.0:
        raise ValueError(f"q: expected a percentile in [0, 100], got {q!r}")
    v = _sorted(values)
    if math.isnan(v[-1]):
        return math.nan
    n = v.size
    at = (n - 1) * (q / 100)  # numpy's virtual index of the linear method
    if at >= n - 1:
        return float(v[-1])
    i = math.floor(at)
    a, b, t = float(v[i]), float(v[i + 1]), at - i
    # numpy's lerp: from the nearer end, so that t = 0 and t = 1 give the values exactly
    return b - (b - a) * (1 - t) if t >= 0.5 else a + (b - a) * t
