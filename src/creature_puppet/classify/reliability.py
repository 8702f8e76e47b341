"""How far the classifier's probabilities can be trusted as confidences (issue: calibration).

The top-label reliability of probabilities ``proba`` on samples of known class: the samples are
binned by their confidence (the largest probability); in each bin the mean confidence is compared
with the accuracy (the share whose most probable class is the true one). The expected calibration
error is the sample-weighted mean absolute gap over the bins: 0 when "0.8 confident" means right
8 times in 10. :func:`creature_puppet.outputs.eval_plots.plot_reliability` draws the reliability diagram (accuracy against
confidence per bin, with the diagonal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Reliability:
    """A reliability table.

    Attributes
    ----------
    edges : ndarray of shape (n_bins + 1,) — confidence bin edges, from 0 to 1.
    count : ndarray of shape (n_bins,), int — samples per bin.
    confidence : ndarray of shape (n_bins,) — mean confidence per bin (NaN: empty bin).
    accuracy : ndarray of shape (n_bins,) — share correct per bin (NaN: empty bin).
    ece : float — expected calibration error.
    n : int — samples.
    """

    edges: np.ndarray
    count: np.ndarray
    confidence: np.ndarray
    accuracy: np.ndarray
    ece: float
    n: int

    def to_dict(self) -> dict:
        """Plain data (JSON-ready; empty bins as None)."""
        nan = lambda a: [None if not np.isfinite(v) else float(v) for v in a]  # noqa: E731
        return {"ece": self.ece, "n": self.n, "edges": self.edges.tolist(), "count": self.count.tolist(),
                "confidence": nan(self.confidence), "accuracy": nan(self.accuracy)}

    def format(self) -> str:
        """The table as text, one line per non-empty bin."""
        lines = [f"expected calibration error {self.ece:.3f} over {self.n} samples",
                 "confidence bin | samples | mean confidence | accuracy"]
        for k in np.flatnonzero(self.count):
            lines.append(f"  {self.edges[k]:.1f} - {self.edges[k + 1]:.1f}  | {self.count[k]:7d} | "
                         f"{self.confidence[k]:15.3f} | {self.accuracy[k]:.3f}")
        return "\n".join(lines)


def reliability(proba: np.ndarray, truth: np.ndarray, *, n_bins: int = 10) -> Reliability:
    """The top-label reliability table and expected calibration error.

    Parameters
    ----------
    proba : ndarray of shape (n_samples, n_classes) — probabilities (rows sum to 1).
    truth : ndarray of shape (n_samples,), int — index of the true class of each sample.
    n_bins : equal-width confidence bins over [0, 1].

    Returns
    -------
    Reliability
    """
    P = np.asarray(proba, dtype=float)
    y = np.asarray(truth)
    if P.ndim != 2 or y.shape != (P.shape[0],):
        raise ValueError(f"proba (n, n_classes) and truth (n,) expected, got {P.shape} and {y.shape}")
    if not (isinstance(n_bins, (int, np.integer)) and n_bins >= 1):
        raise ValueError(f"n_bins: expected a positive integer, got {n_bins!r}")
    edges = np.linspace(0.0, 1.0, n_bins + 1)
    conf = P.max(axis=1) if P.shape[0] else np.zeros(0)
    hit = (np.argmax(P, axis=1) == y).astype(float) if P.shape[0] else np.zeros(0)
    b = np.clip(np.searchsorted(edges, conf, side="right") - 1, 0, n_bins - 1)  # 1.0 falls in the last bin
    count = np.bincount(b, minlength=n_bins).astype(np.int64)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_conf = np.bincount(b, weights=conf, minlength=n_bins) / count
        acc = np.bincount(b, weights=hit, minlength=n_bins) / count
    n = int(P.shape[0])
    ece = float(np.nansum(count * np.abs(mean_conf - acc)) / n) if n else float("nan")
    return Reliability(edges=edges, count=count, confidence=mean_conf, accuracy=acc, ece=ece, n=n)
