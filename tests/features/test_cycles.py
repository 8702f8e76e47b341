"""Cycle extraction and phase alignment on real clips and characters."""

import numpy as np
import pytest

from creature_puppet.core.motion import CharacterMotion, DofTable
from creature_puppet.features.cycles import (
    autocorrelation_period,
    character_cycle_samples,
    character_period_frames,
    limb_signals,
    performer_cycle,
    sampled_end_gap,
)
from creature_puppet.io.gltf import read_gltf
from creature_puppet.io.performer import read_performer


@pytest.mark.parametrize(
    "name, lo, hi",
    [
        ("cmu/cmu_06_01_walk", 0.95, 1.35),
        ("cmu/cmu_07_12_brisk_walk", 0.75, 1.1),
        ("bandai/dataset-2_walk_normal_001", 0.95, 1.3),
        ("cmu/cmu_02_03_run_jog", 0.6, 0.9),
        ("bandai/dataset-2_run_normal_001", 0.6, 0.9),
    ],
)
def test_stride_period_of_real_clips(data_root, name, lo, hi):
    m = read_performer(data_root / "human" / f"{name}.bvh", fps=30.0)
    c = performer_cycle(m)
    assert lo < c.period_s < hi and c.score > 0.85 and c.n_cycles >= 1
    # phase 0 is the left foot's most forward point: one period later it is there again
    fwd = limb_signals(m.positions)[:, 2 * 3 + 2]  # l_foot forward of the torso, facing frame
    s = int(c.start_frame)
    k = int(round(c.start_frame + c.period_frames))
    assert fwd[s] > np.percentile(fwd, 80) and fwd[max(k - 2, 0) : k + 3].max() > np.percentile(fwd, 80)


def test_fold_averages_whole_cycles():
    t = np.arange(200)
    x = np.stack([np.sin(2 * np.pi * t / 25.0), np.cos(2 * np.pi * t / 25.0)], axis=1)
    period, score = autocorrelation_period(x, 10, 60)
    assert abs(period - 25.0) < 0.05 and score > 0.99


def test_character_periods_closed_and_open_loops(data_root):
    fox = read_gltf(data_root / "characters/Fox.glb", fps=30.0)
    wolf = read_gltf(data_root / "characters/quaternius_Wolf.glb", fps=30.0)
    for c, name in ((fox, "Walk"), (wolf, "AnimalArmature|Walk")):
        anim = c.animation(name)
        table = DofTable.for_skeleton(c.skeleton, list(c.animations.values()))
        d = CharacterMotion.from_animation(c.skeleton, table, anim).dofs
        gap = sampled_end_gap(anim.source_duration_s, 30.0, d.shape[0])
        period = character_period_frames(d, sampled_end_gap=gap)
        if name == "Walk":
            # a closed loop whose key range (0.708 s) is not a whole number of frames: the period
            # is the key range, 21.25 frames, not the 21 sampled intervals
            assert abs(period - anim.source_duration_s * 30.0) < 0.05
        else:
            # an open loop keyed at 1/24 s: it wraps from the last key to the first in about one
            # more key interval (1.25 frames at 30 Hz)
            assert anim.source_duration_s * 30.0 + 0.5 < period < anim.source_duration_s * 30.0 + 2.5
        s = character_cycle_samples(d, 32, sampled_end_gap=gap)
        assert s.shape == (32, d.shape[1])
        # the samples close the loop: the step from the last sample back to the first is like any other
        steps = np.linalg.norm(np.diff(np.vstack([s, s[:1]]), axis=0), axis=1)
        assert steps[-1] < 2.5 * np.median(steps)
