"""Recognition as a performer feels it: the sliding recogniser tick by tick on real clips.

* **Walk + gesture** (:func:`walk_gesture_clips`): every shared walk of a subject or style in no
  spec, with the elbows and hands of a real gesture clip (waves, raised hands, bye-bye)
  transplanted frame by frame in the walker's facing frame (:func:`~creature_puppet.classify.
  transplant_arms`), plus the real CMU 06_02 walk with a dribble (its walking stretch). The
  creature should keep walking: SPEC section 5, "simultaneous motions".
* **Latency performances** (:data:`LATENCY_PERFORMANCES`): real clips joined (gesture -> cyclic
  motion -> gesture), one per cyclic class of the Fox-like specs, beside the evaluation's own
  joined performances.
* :func:`sliding_recognition` runs :func:`~creature_puppet.classify.recogniser.recognise_clip`
  on clips with a per-frame truth and measures the tick accuracy, the label switches per minute
  inside each stretch of one truth (after the recogniser has first reached it: the entry is the
  latency's business), and the latency from each onset of a truth to the first tick whose label
  is it. This is the recogniser's own latency; the graph adds the wait for the end of the
  current vertex (``eval`` measures both together).
* :func:`unit_reliability`: the calibration of the unit probabilities (expected calibration
  error, reliability table; :func:`~creature_puppet.outputs.eval_plots.plot_reliability` draws it).
* :func:`recognition_summary` / :func:`format_recognition`: all of it for one classifier.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..classify import transplant_arms
from ..classify.classifier import MotionClassifier
from ..classify.recogniser import recognise_clip
from ..classify.reliability import Reliability, reliability
from ..classify.smoothing import SmoothingConfig
from ..config import PuppetSpec
from ..core.conventions import NON_CYCLIC
from ..core.motion import PerformerMotion
from .data import DEFAULT_TRUTH, heldout_clips, subject_group
from .performances import load_clip, load_manifest

#: MANIFEST labels of the gesture clips whose arms go onto the walks.
GESTURE_DONORS: tuple[str, ...] = ("wave", "raise_one_arm", "raise_both_arms", "byebye", "bye")
#: The real walk with other motion of the shared data (walking stretch: torso faster than 0.5 m/s).
WALK_DRIBBLE = "human/cmu/cmu_06_02_walk_forward_dribble.bvh"
#: Joined performances of clips in no example spec: one per cyclic class, from standing
#: gestures into the motion and out of it again.
LATENCY_PERFORMANCES: tuple[dict, ...] = (
    {"name": "wave_walk_bow", "pieces": [
        {"name": "wave", "file": "human/bandai/dataset-2_wave-both-hands_elderly_001.bvh"},
        {"name": "walk", "file": "human/bandai/dataset-1_walk_masculinity_001.bvh"},
        {"name": "bow", "file": "human/bandai/dataset-1_bow_tired_001.bvh"},
    ]},
    {"name": "raise_run_byebye", "pieces": [
        {"name": "raise", "file": "human/bandai/dataset-2_raise-up-right-hand_active_001.bvh"},
        {"name": "run", "file": "human/cmu/cmu_02_03_run_jog.bvh"},
        {"name": "byebye", "file": "human/bandai/dataset-1_byebye_angry_001.bvh"},
    ]},
)  # fmt: skip


def _donor_arms(walker: np.ndarray, donor: np.ndarray, ratio: float) -> np.ndarray:
    """The walker (n, 15, 3) with the donor's arms, the donor cycled from a quarter of its length
    (past its standing start) to the walker's length; facings frame by frame."""
    n, m = walker.shape[0], donor.shape[0]
    idx = (np.arange(n) + m // 4) % m
    return transplant_arms(walker[:, None], donor[idx][:, None], ratio)[:, 0]


def walk_gesture_clips(data_root: str | Path | None, spec: PuppetSpec | None = None, *,
                       fps: float = 30.0) -> list[PerformerMotion]:
    """The walk + gesture test set (module docstring), at ``fps``.

    Each walk in no spec gets the arms of one gesture clip in no spec: of the walker's own subject
    group where it has gesture clips (Bandai-Namco datasets), else of all of them, dealt round
    robin; scaled by the walkers' and donors' upright heights.

    Returns
    -------
    list of PerformerMotion — named ``"<walk file> + arms of <donor file>"`` (and the dribble
    clip by its file); ``labels`` the truth per frame: ``"walk"``, or for the dribble clip
    ``"walk"`` on its walking stretch and ``"dribble"`` elsewhere.
    """
    from ..io.assets import resolve
    from ..io.performer import read_performer

    root = Path(data_root) if data_root is not None else None
    manifest = load_manifest(data_root)
    labelled, _ = heldout_clips(data_root, spec)
    walks = [f for f, t in labelled if t == "walk"]
    named = {f for f, _ in labelled}
    donors = sorted(f for f, e in manifest.items() if f in named and set(e.get("labels") or []) & set(GESTURE_DONORS))
    if not walks or not donors:
        raise ValueError("walk_gesture_clips: the shared data has no walk or no gesture clip in no spec")
    by_group: dict[str, list[str]] = {}
    for f in donors:
        by_group.setdefault(subject_group(manifest[f]), []).append(f)
    cache: dict[str, PerformerMotion] = {}

    def read(f: str) -> PerformerMotion:
        if f not in cache:
            cache[f] = read_performer(resolve(f, root), fps=fps)
        return cache[f]

    out = []
    counters: dict[str, int] = {}
    for f in walks:
        g = subject_group(manifest[f])
        pool = by_group.get(g) or donors
        k = counters.get(g, 0)
        counters[g] = k + 1
        d = pool[k % len(pool)]
        w, dm = read(f), read(d)
        pos = _donor_arms(w.positions, dm.positions, w.upright_height() / dm.upright_height())
        out.append(PerformerMotion(pos, w.fps, name=f"{f} + arms of {d}", labels=("walk",) * w.n_frames))
    if WALK_DRIBBLE in manifest:
        c = load_clip(WALK_DRIBBLE, data_root, fps=fps, manifest=manifest).motion
        out.append(PerformerMotion(c.positions, c.fps, name=WALK_DRIBBLE, labels=c.labels))
    return out


def _runs(labels: Sequence[Any]) -> list[tuple[int, int, Any]]:
    out, start = [], 0
    for t in range(1, len(labels) + 1):
        if t == len(labels) or labels[t] != labels[start]:
            out.append((start, t, labels[start]))
            start = t
    return out


def sliding_recognition(
    classifier: MotionClassifier,
    clips: Sequence[PerformerMotion],
    config: SmoothingConfig | None = None,
    *,
    truth: Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """Run the sliding recogniser over clips with a per-frame truth and measure it.

    Parameters
    ----------
    classifier : MotionClassifier — fitted.
    clips : PerformerMotion each with ``labels`` (performer labels per frame, e.g. MANIFEST
        labels); mapped to the classifier's classes by ``truth`` (labels it lacks are not scored).
    config : the hop and smoothing (default ``SmoothingConfig()``).
    truth : performer label -> class (default :data:`~creature_puppet.evaluation.data.DEFAULT_TRUTH`,
        plus each class name to itself).

    Returns
    -------
    dict — ``clips``: per clip ``name``, ``ticks`` scored, ``accuracy`` (ticks whose label is the
    truth), ``switches`` and ``minutes`` inside stretches of one truth after it was first
    reached, ``latency`` (list of {label, onset, frames}; frames None: never reached); and
    totals ``accuracy``, ``switches_per_minute`` (over ``cyclic`` and ``non_cyclic`` truths),
    ``latency_enter`` / ``latency_exit`` (median frames into a cyclic class / back to
    non_cyclic, at onsets after the clip's start; None when there is none).
    """
    config = config or SmoothingConfig()
    classes = [str(c) for c in classifier.classes_]
    extra = {**{c: c for c in classes}, **(truth or {})}

    def truth_of(label: str) -> str | None:
        return extra[label] if label in extra else DEFAULT_TRUTH.label_class(label)

    per = []
    hits = {"cyclic": [0, 0], NON_CYCLIC: [0, 0]}
    sw = {"cyclic": [0, 0.0], NON_CYCLIC: [0, 0.0]}
    enter, exit_ = [], []
    for m in clips:
        if m.labels is None:
            raise ValueError(f"clip {m.name!r}: needs a truth label per frame")
        labels, _, _ = recognise_clip(classifier, m, config)
        fps = classifier.features_.fps
        tr = [truth_of(str(lab)) for lab in (m.labels if abs(m.fps - fps) < 1e-9 else m.resample(fps).labels)]
        tr = [t if t in classes else None for t in tr]
        rec = {"name": m.name, "ticks": 0, "hits": 0, "switches": 0, "minutes": 0.0, "latency": []}
        for a, b, t in _runs(tr):
            if t is None:
                continue
            kind = NON_CYCLIC if t == NON_CYCLIC else "cyclic"
            got = labels[a:b] == t
            hits[kind][0] += int(got.sum())
            hits[kind][1] += b - a
            rec["ticks"] += b - a
            rec["hits"] += int(got.sum())
            first = np.flatnonzero(got)
            if a > 0:
                reach = np.flatnonzero(labels[a:min(len(labels), b + int(fps))] == t)
                lat = int(reach[0]) if reach.size else None
                rec["latency"].append({"label": t, "onset": int(a), "frames": lat})
                if lat is not None:
                    (exit_ if t == NON_CYCLIC else enter).append(lat)
            if first.size:
                s = labels[a + first[0]:b]
                n_sw = int(np.sum(s[1:] != s[:-1]))
                rec["switches"] += n_sw
                rec["minutes"] += s.size / fps / 60.0
                sw[kind][0] += n_sw
                sw[kind][1] += s.size / fps / 60.0
        rec["accuracy"] = rec["hits"] / rec["ticks"] if rec["ticks"] else None
        per.append(rec)
    ratio = lambda h: h[0] / h[1] if h[1] else None  # noqa: E731
    return {
        "config": config.to_dict(),
        "clips": per,
        "accuracy": {k: ratio(v) for k, v in hits.items()},
        "switches_per_minute": {k: ratio(v) for k, v in sw.items()},
        "latency_enter": float(np.median(enter)) if enter else None,
        "latency_exit": float(np.median(exit_)) if exit_ else None,
        "n_onsets": {"enter": len(enter), "exit": len(exit_)},
    }


def load_latency_performances(data_root: str | Path | None, *, fps: float = 30.0,
                              entries: Sequence[dict] = LATENCY_PERFORMANCES) -> list[PerformerMotion]:
    """The joined performances of :data:`LATENCY_PERFORMANCES` (or ``entries``), with the truth
    per frame (the pieces' MANIFEST labels)."""
    manifest = load_manifest(data_root)
    return [load_clip(e, data_root, fps=fps, manifest=manifest).motion for e in entries]


def unit_reliability(classifier: MotionClassifier, clips: Sequence[tuple[PerformerMotion, str]], *,
                     n_bins: int = 10) -> Reliability:
    """Calibration of the classifier's unit probabilities (non-overlapping units, as
    ``classify-eval`` counts them) on clips of one known class each: (motion, class) pairs."""
    from ..classify import classify_clip

    classes = [str(c) for c in classifier.classes_]
    P, y = [], []
    for m, t in clips:
        _, proba = classify_clip(classifier, m, return_proba=True)
        P.append(proba)
        y += [classes.index(t)] * proba.shape[0]
    return reliability(np.concatenate(P) if P else np.zeros((0, len(classes))), np.array(y, dtype=np.int64),
                       n_bins=n_bins)


def recognition_summary(classifier: MotionClassifier, data_root: str | Path | None, spec: PuppetSpec | None = None,
                        config: SmoothingConfig | None = None) -> dict[str, Any]:
    """Every figure of the module docstring for one classifier (the design's, trained on ``spec``).

    Returns
    -------
    dict — ``walk_gesture`` and ``gestures`` (:func:`sliding_recognition` of the walk + gesture
    set and of the standing gesture clips in no spec), ``latency`` (of
    :data:`LATENCY_PERFORMANCES`), ``flicker`` (of the walks and runs in no spec),
    ``reliability`` (unit probabilities on the held-out clips, :class:`Reliability` as a dict).
    """
    from ..io.assets import resolve
    from ..io.performer import read_performer

    config = config or SmoothingConfig()
    manifest = load_manifest(data_root)
    labelled, _ = heldout_clips(data_root, spec)
    fps = classifier.features_.fps
    root = Path(data_root) if data_root is not None else None
    motions = []
    for f, t in labelled:
        m = read_performer(resolve(f, root), fps=fps)
        motions.append((PerformerMotion(m.positions, m.fps, name=f, labels=(t,) * m.n_frames), t))
    gestures = [m for m, t in motions if set(manifest.get(m.name, {}).get("labels") or []) & set(GESTURE_DONORS)]
    cyclic = [m for m, t in motions if t != NON_CYCLIC]
    return {
        "walk_gesture": sliding_recognition(classifier, walk_gesture_clips(data_root, spec, fps=fps), config),
        "gestures": sliding_recognition(classifier, gestures, config),
        "latency": sliding_recognition(classifier, load_latency_performances(data_root, fps=fps), config),
        "flicker": sliding_recognition(classifier, cyclic, config),
        "reliability": unit_reliability(classifier, motions).to_dict(),
    }


def format_recognition(summary: Mapping[str, Any]) -> str:
    """The figures of :func:`recognition_summary` as text lines."""
    s = summary
    f = lambda v: "-" if v is None else f"{v:.3f}"  # noqa: E731
    lat = s["latency"]
    return "\n".join([
        f"walk + gesture: {f(s['walk_gesture']['accuracy']['cyclic'])} of the ticks walk "
        f"({len(s['walk_gesture']['clips'])} clips)",
        f"standing gestures: {f(s['gestures']['accuracy'][NON_CYCLIC])} of the ticks non_cyclic "
        f"({len(s['gestures']['clips'])} clips)",
        f"latency (recogniser): into a cyclic motion {lat['latency_enter']} frames, back to non_cyclic "
        f"{lat['latency_exit']} frames (median over {lat['n_onsets']['enter']} and {lat['n_onsets']['exit']} onsets)",
        f"label switches per minute inside one motion: walks and runs "
        f"{f(s['flicker']['switches_per_minute']['cyclic'])} ({len(s['flicker']['clips'])} clips)",
        f"unit probabilities: expected calibration error {s['reliability']['ece']:.3f} over "
        f"{s['reliability']['n']} units",
    ])
