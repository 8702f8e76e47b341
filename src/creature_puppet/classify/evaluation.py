"""Classifying clips unit by unit, and measuring the classifier on held-out clips.

``classify_clip`` labels the non-overlapping units (stride L) of a clip, as the runtime does
(one unit every L frames). ``evaluate_classifier`` trains on a spec and counts, over the units of
held-out clips of known meaning, a confusion matrix; ``leave_one_clip_out`` retrains without each
of the spec's own clips in turn. ``heldout_clips`` picks the honest evaluation clips of the shared
data from its MANIFEST: every labelled clip the spec does not name, with MANIFEST labels mapped to
the spec's classes.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..config import PuppetSpec, load_spec
from ..core.conventions import PERFORMER_INDEX, UP_AXIS
from ..core.motion import PerformerMotion
from ..features.pose import reference_scale
from ..io.assets import DesignData, default_data_root, load_design_data, resolve
from .classifier import NON_CYCLIC, MotionClassifier, ovr_from_ovo
from .training import _unique_motions, design_classifier, design_training_set, spec_features
from .units import UnitFeatureSpec, unit_features

#: MANIFEST labels of the shared data that are gestures (performed in place): the background class.
GESTURE_LABELS: tuple[str, ...] = (
    "raise_one_arm", "raise_both_arms", "wave", "bow", "punch", "bye", "byebye", "call", "respond", "guide", "kick",
    "slash",
)  # fmt: skip
#: MANIFEST label -> class of the Fox-like specs (cyclic classes ``walk`` and ``run``). Labels not
#: listed (walk_back, walk_sideways, walk_turn, dance_short, mixed clips, unlabelled Kinect takes)
#: are ambiguous for these classes and reported apart.
DEFAULT_TRUTH: dict[str, str] = {"walk": "walk", "run": "run", "dash": "run", **{g: NON_CYCLIC for g in GESTURE_LABELS}}


def airborne_fraction(motion: PerformerMotion, *, clearance_m: float = 0.05) -> float:
    """Fraction of a clip's frames with both foot joints more than ``clearance_m`` (at the
    reference height; scaled with the performer) above the clip's floor (the 5th percentile of
    the lower foot joint): a run has a flight phase, a walk and a "grounded" jog have none."""
    i = PERFORMER_INDEX
    p = motion.positions
    feet = np.minimum(p[:, i["l_foot"], UP_AXIS], p[:, i["r_foot"], UP_AXIS])
    floor = np.percentile(feet, 5)
    clearance = clearance_m / reference_scale(motion.standing_height())
    return float(np.mean(feet - floor > clearance))


def classify_clip(
    classifier: MotionClassifier,
    motion: PerformerMotion,
    *,
    unit_frames: int | None = None,
    height_m: float | None = None,
    return_proba: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Labels of a clip's non-overlapping units, as the runtime classifies them.

    Parameters
    ----------
    classifier : a fitted MotionClassifier.
    motion : the clip; resampled to the classifier's rate first.
    unit_frames : L; must equal the classifier's (default: the classifier's).
    height_m : the performer's standing height (default: estimated from the clip).
    return_proba : also return the class probabilities.

    Returns
    -------
    labels : ndarray of shape (n_units,), str — unit ``k`` covers frames ``k L : (k + 1) L`` of
        the resampled clip; a trailing partial unit is dropped.
    proba : ndarray of shape (n_units, n_classes), only with ``return_proba``.
    """
    spec = classifier.features_
    L = spec.unit_frames if unit_frames is None else int(unit_frames)
    if L != spec.unit_frames:
        raise ValueError(f"unit_frames: the classifier was trained on {spec.unit_frames}-frame units, got {L}")
    m = motion if abs(motion.fps - spec.fps) < 1e-9 else motion.resample(spec.fps)
    h = m.standing_height() if height_m is None else float(height_m)
    X = unit_features(m.positions, m.fps, height_m=h, stride=L, spec=spec)
    if X.shape[0] == 0:
        empty = np.zeros(0, dtype=classifier.classes_.dtype)
        return (empty, np.zeros((0, classifier.classes_.size))) if return_proba else empty
    dec = classifier.decision_function_ovo(X)
    labels = classifier.classes_[np.argmax(ovr_from_ovo(dec, classifier.classes_.size), axis=1)]
    if return_proba:
        return labels, classifier._proba_from_ovo(dec)
    return labels


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Unit-level results on labelled clips.

    Attributes
    ----------
    classes : tuple of str — the classifier's classes (confusion columns).
    truths : tuple of str — the true labels met (confusion rows).
    confusion : ndarray of shape (n_truths, n_classes), int — units of truth r labelled c.
    clips : list of dict — per clip: ``file``, ``truth``, ``predicted`` (labels per unit).
    report : dict — the training report (from :func:`design_classifier`), if trained here.
    """

    classes: tuple[str, ...]
    truths: tuple[str, ...]
    confusion: np.ndarray
    clips: list[dict[str, Any]]
    report: dict[str, Any] = field(default_factory=dict)

    def recall(self, truth: str) -> float:
        """Fraction of the units of ``truth`` labelled ``truth`` (NaN if none)."""
        if truth not in self.truths:
            return float("nan")
        row = self.confusion[self.truths.index(truth)]
        hit = row[self.classes.index(truth)] if truth in self.classes else 0
        return float(hit / row.sum()) if row.sum() else float("nan")

    def cyclic_accuracy(self) -> float:
        """Fraction of the units of every cyclic truth class labelled correctly."""
        rows = [t for t in self.truths if t != NON_CYCLIC and t in self.classes]
        hit = sum(self.confusion[self.truths.index(t), self.classes.index(t)] for t in rows)
        total = sum(self.confusion[self.truths.index(t)].sum() for t in rows)
        return float(hit / total) if total else float("nan")

    def subset(self, keep: Callable[[dict[str, Any]], bool]) -> Evaluation:
        """The evaluation restricted to the clips for which ``keep(clip_dict)`` holds."""
        return _evaluation(self.classes, [c for c in self.clips if keep(c)], self.report)

    def format(self) -> str:
        """The confusion matrix as a text table, with recalls."""
        w = max([len(t) for t in self.truths + self.classes] + [10])
        head = " " * w + " | " + " ".join(f"{c:>{w}}" for c in self.classes) + " | recall"
        lines = [head, "-" * len(head)]
        for r, t in enumerate(self.truths):
            rec = f"{self.recall(t):.3f}" if t in self.classes else "-"
            lines.append(f"{t:>{w}} | " + " ".join(f"{v:>{w}d}" for v in self.confusion[r]) + f" | {rec}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON-ready)."""
        return {
            "classes": list(self.classes),
            "truths": list(self.truths),
            "confusion": self.confusion.tolist(),
            "recall": {t: self.recall(t) for t in self.truths},
            "cyclic_accuracy": self.cyclic_accuracy(),
            "clips": [{**c, "predicted": list(c["predicted"])} for c in self.clips],
        }


def _evaluation(classes: Sequence[str], clips: list[dict[str, Any]], report: dict[str, Any] | None = None) -> Evaluation:
    classes = tuple(str(c) for c in classes)
    truths = tuple(sorted({c["truth"] for c in clips}, key=lambda t: (t not in classes, classes.index(t) if t in classes else 0, t)))
    conf = np.zeros((len(truths), len(classes)), dtype=np.int64)
    for c in clips:
        r = truths.index(c["truth"])
        for lab in c["predicted"]:
            conf[r, classes.index(str(lab))] += 1
    return Evaluation(classes=classes, truths=truths, confusion=conf, clips=clips, report=dict(report or {}))


def _design(spec_or_design: str | Path | PuppetSpec | DesignData, data_root: str | Path | None) -> DesignData:
    if isinstance(spec_or_design, DesignData):
        return spec_or_design
    spec = spec_or_design if isinstance(spec_or_design, PuppetSpec) else load_spec(spec_or_design)
    return load_design_data(spec, data_root)


def evaluate_classifier(
    spec_or_design: str | Path | PuppetSpec | DesignData,
    clips: Iterable[tuple[str | Path | PerformerMotion, str]],
    *,
    data_root: str | Path | None = None,
    classifier: MotionClassifier | None = None,
    skip_units: int = 0,
    **design_kwargs: Any,
) -> Evaluation:
    """Train on a spec (unless ``classifier`` is given) and classify the units of labelled clips.

    Parameters
    ----------
    spec_or_design : a spec file, a PuppetSpec or a loaded DesignData.
    clips : (clip, true label) pairs; a clip is a path (relative to ``data_root`` unless
        absolute) or a PerformerMotion.
    data_root : where the spec's and the clips' relative paths point.
    classifier : a fitted classifier to evaluate instead of training one.
    skip_units : leave out each clip's first units (a T-pose or standing start).
    design_kwargs : passed to :func:`design_classifier`.

    Returns
    -------
    Evaluation — unit-level confusion matrix (rows: truth, columns: classes).
    """
    from ..io.performer import read_performer

    report: dict[str, Any] = {}
    if classifier is None:
        design = _design(spec_or_design, data_root)
        classifier, report = design_classifier(design, **design_kwargs)
    out = []
    for clip, truth in clips:
        if isinstance(clip, PerformerMotion):
            motion, name = clip, clip.name
        else:
            motion = read_performer(resolve(str(clip), data_root), fps=classifier.features_.fps)
            name = str(clip)
        pred = classify_clip(classifier, motion)
        out.append({"file": name, "truth": str(truth), "predicted": tuple(str(p) for p in pred[skip_units:])})
    return _evaluation(classifier.classes_, out, report)


def leave_one_clip_out(
    spec_or_design: str | Path | PuppetSpec | DesignData,
    *,
    data_root: str | Path | None = None,
    classifier: MotionClassifier | None = None,
    features: UnitFeatureSpec | None = None,
    use_range_clips: bool = True,
    **training_kwargs: Any,
) -> Evaluation:
    """Retrain without each of the spec's clips in turn (its windows and every copy made from
    them) and classify that clip's units. A class whose only clip is held out cannot be
    recognised in that round: its units count as errors, as they would for the designer.

    Returns
    -------
    Evaluation — the truth of a clip is its training label.
    """
    from sklearn.base import clone

    design = _design(spec_or_design, data_root)
    params = design.spec.parameters
    spec = spec_features(params, features)
    ts = design_training_set(design, params, use_range_clips=use_range_clips, features=spec, **training_kwargs)
    motions = [perf for _, _, perf in design.cyclic]
    labels = [pair.name for pair, _, _ in design.cyclic]
    background = _unique_motions(list(design.non_cyclic) + (list(design.performer_range) if use_range_clips else []))
    motions += background
    labels += [NON_CYCLIC] * len(background)
    base = classifier or MotionClassifier(blocks=spec.block_widths)
    base = base.set_params(features=spec)
    out = []
    classes = sorted(set(labels))
    for ci, (motion, truth) in enumerate(zip(motions, labels, strict=True)):
        keep = (ts.clip != ci) & (ts.donor != ci)
        if np.unique(ts.y[keep]).size < 2:
            continue
        clf = clone(base).fit(ts.X[keep], ts.y[keep], groups=ts.groups[keep])
        pred = classify_clip(clf, motion)
        out.append({"file": motion.name, "truth": truth, "predicted": tuple(str(p) for p in pred)})
    return _evaluation(classes, out)


def heldout_clips(
    data_root: str | Path | None,
    spec: PuppetSpec | None = None,
    *,
    truth: Mapping[str, str] | None = None,
) -> tuple[list[tuple[str, str]], list[tuple[str, str]]]:
    """The shared data's evaluation clips for a spec, from its ``MANIFEST.json``.

    Parameters
    ----------
    data_root : the shared data folder.
    spec : clips it names (cyclic, non-cyclic, range of motion) are left out.
    truth : MANIFEST label -> class (default :data:`DEFAULT_TRUTH`); a clip whose labels all map
        to one class gets it.

    Returns
    -------
    labelled : list of (file, class) — clips of unambiguous meaning for the spec's classes.
    other : list of (file, "+"-joined MANIFEST labels) — mixed, ambiguous or unlabelled clips.
    """
    root = Path(data_root if data_root is not None else default_data_root())
    manifest = json.loads((root / "MANIFEST.json").read_text(encoding="utf-8"))
    truth = dict(DEFAULT_TRUTH if truth is None else truth)
    named: set[str] = set()
    if spec is not None:
        for c in spec.cyclic:
            named |= {r.file for r in c.performer}
        named |= {r.file for r in spec.non_cyclic} | {r.file for r in spec.performer_range}
    labelled, other = [], []
    for e in manifest:
        if e.get("kind") != "human" or e["file"] in named:
            continue
        labs = list(e.get("labels") or [])
        mapped = {truth.get(lab) for lab in labs}
        if labs and len(mapped) == 1 and None not in mapped:
            labelled.append((e["file"], mapped.pop()))
        else:
            other.append((e["file"], "+".join(labs) or "unlabelled"))
    return labelled, other
