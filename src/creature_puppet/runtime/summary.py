"""A performance run through the runtime in one line of text (``creature-puppet run`` and ``demo``)."""

from __future__ import annotations

import numpy as np

__all__ = ["format_performance"]


def format_performance(perf) -> str:
    """Ticks, rate, the share of each recognised class and the step time (median, p99).

    Parameters
    ----------
    perf : Performance — ``labels`` (n_ticks,), ``n_ticks``, ``fps`` and ``step_s`` (n_ticks,) seconds.
    """
    labels, counts = np.unique(np.array(perf.labels), return_counts=True)
    share = ", ".join(f"{lab} {c / perf.n_ticks:.0%}" for lab, c in zip(labels, counts, strict=True))
    return (f"{perf.n_ticks} frames at {perf.fps:g} fps: {share}; step median {np.median(perf.step_s) * 1e3:.3f} ms, "
            f"p99 {np.percentile(perf.step_s, 99) * 1e3:.3f} ms")
