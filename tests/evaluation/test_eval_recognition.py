"""Recognition as a performer feels it, on real clips: the walk + gesture set, the sliding
recogniser's accuracy, flicker and latency (issue: recognition that holds for any performer)."""

from pathlib import Path

import numpy as np
import pytest

from creature_puppet.classify import NON_CYCLIC, design_classifier
from creature_puppet.classify.smoothing import SmoothingConfig
from creature_puppet.core.conventions import PERFORMER_INDEX
from creature_puppet.evaluation import DEFAULT_CLIPS, load_clip
from creature_puppet.evaluation.data import heldout_clips
from creature_puppet.evaluation.recognition import (
    WALK_DRIBBLE,
    load_latency_performances,
    sliding_recognition,
    walk_gesture_clips,
)
from creature_puppet.io.assets import load_design_data
from creature_puppet.io.performer import read_performer
from creature_puppet.io.spec import load_spec

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
ARMS = [PERFORMER_INDEX[m] for m in ("l_elbow", "l_hand", "r_elbow", "r_hand")]
REST = [k for k in range(15) if k not in ARMS]


@pytest.fixture(scope="module")
def fox(data_root):
    design = load_design_data(load_spec(EXAMPLES / "fox.toml"), data_root)
    return design, design_classifier(design)[0]


@pytest.fixture(scope="module")
def walk_gesture(data_root, fox):
    return walk_gesture_clips(data_root, fox[0].spec)


def test_walk_gesture_set_is_every_walk_in_no_spec_with_real_arms(data_root, fox, walk_gesture):
    labelled, _ = heldout_clips(data_root, fox[0].spec)
    walks = [f for f, t in labelled if t == "walk"]
    assert len(walk_gesture) == len(walks) + 1 and walk_gesture[-1].name == WALK_DRIBBLE
    first = walk_gesture[0]
    walk_file, donor_file = first.name.split(" + arms of ")
    assert walk_file == walks[0] and "/bandai/" in donor_file
    w = read_performer(data_root / walk_file, fps=30.0)
    assert np.array_equal(first.positions[:, REST], w.positions[:, REST])  # legs, torso, head: the walker's
    assert np.abs(first.positions[:, ARMS] - w.positions[:, ARMS]).max() > 0.1  # arms: the gesture's
    assert set(first.labels) == {"walk"} and {"walk", "dribble"} <= set(walk_gesture[-1].labels)


def test_walk_with_gesturing_arms_keeps_walking_and_standing_gestures_stay(data_root, fox, walk_gesture):
    _, clf = fox
    wg = sliding_recognition(clf, walk_gesture)
    # measured 0.942 of the ticks walk (the whole-body layout: 0.486)
    assert wg["accuracy"]["cyclic"] >= 0.90
    gestures = [load_clip(e, data_root).motion for e in DEFAULT_CLIPS
                if isinstance(e, str) and any(g in e for g in ("wave", "raise", "bow", "byebye"))]
    assert len(gestures) == 6
    st = sliding_recognition(clf, gestures)
    assert st["accuracy"][NON_CYCLIC] >= 0.97 and st["accuracy"]["cyclic"] is None


def test_latency_and_flicker_of_the_sliding_recogniser(data_root, fox):
    _, clf = fox
    perfs = load_latency_performances(data_root)
    assert [m.name for m in perfs] == ["wave_walk_bow", "raise_run_byebye"]
    r = sliding_recognition(clf, perfs)
    # measured: into walk 5, into run 11, back to non_cyclic 4-5 frames (the recogniser's own)
    assert r["n_onsets"] == {"enter": 2, "exit": 2}
    assert r["latency_enter"] <= 12 and r["latency_exit"] <= 10
    # the unit-by-unit classifier of the first design waits for a completed unit
    unit = sliding_recognition(clf, perfs, SmoothingConfig(hop=10, method="none"))
    assert unit["latency_enter"] > r["latency_enter"]
    walks = [load_clip(e, data_root).motion for e in ("human/cmu/cmu_02_01_walk.bvh", "human/cmu/cmu_06_01_walk.bvh",
                                                       "human/bandai/dataset-1_walk_happy_001.bvh")]
    f = sliding_recognition(clf, walks)
    assert f["switches_per_minute"]["cyclic"] <= 2.0


def test_unit_reliability_counts_every_unit(data_root, fox):
    from creature_puppet.evaluation.recognition import unit_reliability

    _, clf = fox
    clips = [(read_performer(data_root / f, fps=30.0), t) for f, t in
             (("human/cmu/cmu_06_01_walk.bvh", "walk"), ("human/bandai/dataset-2_wave-both-hands_active_001.bvh", NON_CYCLIC))]
    r = unit_reliability(clf, clips)
    assert r.n == sum(m.n_frames // 10 for m, _ in clips) and 0.0 <= r.ece < 0.2
    assert r.count.sum() == r.n and np.all(r.confidence[r.count > 0] >= 1 / 3)
