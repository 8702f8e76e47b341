"""Numbers as the evaluation's results hold them: rounded, finite or None."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np


def none_if_nan(x: Any) -> Any:
    """``x``, or None for a float that is not finite."""
    return None if isinstance(x, float) and not np.isfinite(x) else x


def rounded(x: Any, nd: int = 4) -> float | None:
    """``x`` as a float rounded to ``nd`` decimals; None for None or a value that is not finite."""
    if x is None:
        return None
    x = float(x)
    return round(x, nd) if np.isfinite(x) else None


def finite_median(xs: Iterable[float | None]) -> float | None:
    """Median of the finite values among ``xs`` (None when there is none)."""
    a = np.array([x for x in xs if x is not None and np.isfinite(x)], dtype=float)
    return float(np.median(a)) if a.size else None
