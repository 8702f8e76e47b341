"""The folds of the classifier evaluation, from scikit-learn's splitters: which clips each fold
tests. A fold's training set is everything else (the training windows of its clips, and every
copy made from them, are left out: :func:`~.classification.leave_clips_out`).

* :func:`clip_folds`: the labelled clips dealt into folds stratified by class
  (``StratifiedGroupKFold``, one group per clip: no clip is on both sides).
* :func:`subject_folds`: one fold per subject group (``LeaveOneGroupOut`` over
  :func:`~.data.subject_group`).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .data import subject_group

__all__ = ["CLIP_FOLDS", "clip_folds", "natural_key", "subject_folds"]

#: Folds of :func:`clip_folds` (and of ``leave_clips_out``).
CLIP_FOLDS = 10


def natural_key(name: str) -> tuple:
    """Sort key putting ``clips-2`` before ``clips-10``."""
    return tuple(int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name))


def clip_folds(files: Sequence[tuple[str, str]], n_folds: int = CLIP_FOLDS) -> dict[str, str]:
    """Deal clips into ``n_folds`` folds, stratified by class.

    The (file, class) pairs, sorted by class, then file, are split by scikit-learn's
    ``StratifiedGroupKFold`` (no shuffling) with one group per clip: every fold holds about the
    same mix of classes, and consecutive clips of a class, such as two takes of one style
    (``..._001``, ``..._002``), land in different folds (on the shared data's 212 labelled clips
    of the Fox spec: per class, fold sizes differ by at most one, and no two takes of a style
    share a fold). The folds depend on the names and classes only, not on the order given.

    Parameters
    ----------
    files : (file, class) pairs.
    n_folds : folds; 0, or at least the number of clips: one fold per clip (leave one clip out,
        ``LeaveOneGroupOut`` by file).

    Returns
    -------
    dict — file -> fold name: ``"clips-1"`` ... ``"clips-<n_folds>"``, or the file itself with one
    fold per clip.
    """
    from sklearn.model_selection import LeaveOneGroupOut, StratifiedGroupKFold

    if not (isinstance(n_folds, (int, np.integer)) and n_folds >= 0) or n_folds == 1:
        raise ValueError(f"n_folds: expected 0 (one fold per clip) or an integer >= 2, got {n_folds!r}")
    ordered = sorted(dict(files).items(), key=lambda ft: (ft[1], ft[0]))
    if not ordered:
        return {}
    names = np.array([f for f, _ in ordered])
    if n_folds == 0 or n_folds >= len(ordered):
        splits = LeaveOneGroupOut().split(names, groups=names)
        return {f: f for _, test in splits for f in names[test]}
    y = np.array([c for _, c in ordered])
    splits = StratifiedGroupKFold(n_splits=int(n_folds)).split(names, y, groups=np.arange(len(ordered)))
    return {str(f): f"clips-{k + 1}" for k, (_, test) in enumerate(splits) for f in names[test]}


def subject_folds(files: Sequence[tuple[str, str]], manifest: Mapping[str, Mapping[str, Any]]) -> dict[str, str]:
    """One fold per subject group (``LeaveOneGroupOut``): file -> the :func:`~.data.subject_group`
    of its MANIFEST entry (``"spec"`` for a file the MANIFEST lacks)."""
    from sklearn.model_selection import LeaveOneGroupOut

    names = np.array(list(dict(files)))
    if names.size == 0:
        return {}
    groups = np.array([subject_group(manifest[f]) if f in manifest else "spec" for f in names])
    return {str(f): str(groups[test[0]]) for _, test in LeaveOneGroupOut().split(names, groups=groups)
            for f in names[test]}
