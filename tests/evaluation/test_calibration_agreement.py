"""One performer calibration: ``classify`` (offline unit labels of a clip) and the runtime
(``run_performance(...).labels`` at unit boundaries) normalise a performer alike, so they give
the same label to every unit, on real clips (at their own rates) and on the demo performance."""

import numpy as np
import pytest

from creature_puppet.classify import classify_clip
from creature_puppet.core.conventions import NON_CYCLIC
from creature_puppet.demo import demo_performer
from creature_puppet.io.performer import read_performer
from creature_puppet.runtime import run_performance

CLIPS = [
    "human/cmu/cmu_06_01_walk.bvh",  # 60 Hz: classify resamples the clip, the runtime interpolates by time
    "human/cmu/cmu_07_12_brisk_walk.bvh",
    "human/cmu/cmu_02_06_bend_over_scoop_rise_lift_arm.bvh",
    "human/bandai/dataset-2_walk_elderly_001.bvh",
    "human/bandai/dataset-1_bow_old_001.bvh",
    "human/bandai/dataset-2_wave-both-hands_normal_001.bvh",
    "human/bandai/dataset-2_raise-up-right-hand_elderly_001.bvh",
    "kinect/msrc12_P1_1_1_p19.csv",  # a real sensor: bones that stretch from frame to frame
]


def unit_labels(model, motion):
    """(offline, live): the labels ``classify`` and ``run`` give each complete unit."""
    offline = np.asarray(classify_clip(model.classifier, motion), dtype=str)
    L = model.parameters.unit_frames
    live = np.asarray(run_performance(model, motion).labels, dtype=str)[L - 1::L]
    return offline, live


@pytest.mark.parametrize("name", CLIPS)
def test_classify_and_run_agree_on_every_unit_of_real_clips(fox_model, data_root, name):
    offline, live = unit_labels(fox_model, read_performer(data_root / name))
    assert offline.size >= 5 and live.size == offline.size
    assert list(offline) == list(live)


def test_classify_and_run_agree_on_the_demo_performance(demo_model):
    # the demo model on the demo performance (its head stands higher over its legs than a mocap
    # rig's: two height estimates of it differed by 0.25 m, and 3 of these 45 units with them)
    offline, live = unit_labels(demo_model, demo_performer())
    assert offline.size == 45
    assert list(offline) == list(live)
    assert {"walk", NON_CYCLIC} <= set(offline)  # both decisions are exercised
