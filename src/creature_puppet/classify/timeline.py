"""The motion classifier's labels of a clip as text: one symbol per motion unit (``creature-puppet classify``)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["format_classification"]


def format_classification(labels: np.ndarray, proba: np.ndarray, classes: Sequence[str], *, unit_frames: int,
                          fps: float, source: str = "clip", verbose: bool = False) -> str:
    """A timeline of unit labels (first letter of each class, ``.`` for ``non_cyclic``) with its
    legend, optionally one line per unit with the class probabilities, and the units per class.

    Parameters
    ----------
    labels : ndarray of shape (n_units,), str — the label of each unit.
    proba : ndarray of shape (n_units, n_classes), float — class probabilities per unit.
    classes : sequence of str, length n_classes — the columns of ``proba``.
    unit_frames : int — L, frames per unit at ``fps``.
    fps : float — the internal rate.
    source : str — what the clip is called in the first line.
    verbose : bool — add the per-unit lines.
    """
    classes = [str(c) for c in classes]
    L = unit_frames
    symbols = {c: (c[0].upper() if c != "non_cyclic" else ".") for c in classes}
    lines = [f"{source}: {len(labels)} units of {L} frames at {fps:g} fps "
             f"(legend: " + ", ".join(f"{v} {k}" for k, v in symbols.items()) + ")",
             "timeline: " + "".join(symbols[str(x)] for x in labels)]
    if verbose:
        for k, (lab, pr) in enumerate(zip(labels, proba, strict=True)):
            t = k * L / fps
            lines.append(f"  unit {k:4d}  {t:7.2f} s  {lab:<12} "
                         + "  ".join(f"{c} {p:.2f}" for c, p in zip(classes, pr, strict=True)))
    values, counts = np.unique(np.asarray(labels).astype(str), return_counts=True)
    lines.append("units per class: " + ", ".join(f"{v} {c}" for v, c in zip(values, counts, strict=True)))
    return "\n".join(lines)
