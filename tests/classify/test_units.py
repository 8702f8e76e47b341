"""Unit features on real clips: layout, batched equals single (ring buffer), resampling, and
invariance to heading, position on the stage and performer size."""

import numpy as np
import pytest

from creature_puppet.classify import UnitFeatureSpec, unit_features, unit_starts, window_features
from creature_puppet.core import quat
from creature_puppet.core.conventions import PERFORMER_INDEX
from creature_puppet.io.performer import read_performer

WALK = "human/bandai/dataset-2_walk_normal_001.bvh"
CMU_WALK = "human/cmu/cmu_05_01_walk.bvh"


@pytest.fixture(scope="module")
def walk(data_root):
    return read_performer(data_root / WALK, fps=30.0)


def test_layout_is_declared():
    spec = UnitFeatureSpec()
    assert spec.block_widths == (10 * 42, 9 * 42, 8 * 42) and spec.n_features == 1134
    assert len(set(spec.names)) == spec.n_features
    assert spec.names[0] == "pos[0].head.x" and "acc[7].r_foot.z" in spec.names
    assert "r_hip" not in spec.markers and "torso" in spec.markers  # hips root: r_hip mirrors l_hip
    assert "torso" not in UnitFeatureSpec(root="torso").markers
    assert UnitFeatureSpec(unit_frames=6).n_features == 42 * (6 + 5 + 4)
    with pytest.raises(ValueError, match="root"):
        UnitFeatureSpec(root="pelvis")
    with pytest.raises(ValueError, match="unit_frames"):
        UnitFeatureSpec(unit_frames=2)


def test_every_window_and_strided_units(walk):
    X = unit_features(walk.positions, walk.fps, height_m=walk.calibration().height_m)
    assert X.shape == (walk.n_frames - 9, 1134) and np.all(np.isfinite(X))
    Xs = unit_features(walk.positions, walk.fps, height_m=walk.calibration().height_m, stride=10)
    starts = unit_starts(walk.n_frames, unit_frames=10, stride=10)
    assert Xs.shape[0] == walk.n_frames // 10 == starts.size
    assert np.array_equal(Xs, X[starts])
    assert unit_features(walk.positions[:9], walk.fps, height_m=1.3).shape == (0, 1134)
    with pytest.raises(ValueError, match="positions"):
        unit_features(walk.positions[:, :14], walk.fps, height_m=1.3)


def test_window_features_equal_the_batch_and_read_a_ring_buffer(walk):
    h = walk.calibration().height_m
    X = unit_features(walk.positions, walk.fps, height_m=h)
    for start in (0, 37, 150):
        w = walk.positions[start : start + 10]
        assert np.allclose(window_features(w, 30.0, height_m=h), X[start], atol=1e-12)
        ring = np.roll(w, 4, axis=0)  # written in place: the oldest frame now sits at index 4
        assert np.allclose(window_features(ring, 30.0, height_m=h, oldest=4), X[start], atol=1e-12)
    with pytest.raises(ValueError, match="fps"):
        window_features(walk.positions[:10], 60.0, height_m=h)


def test_sixty_hz_input_is_resampled_first(data_root):
    raw = read_performer(data_root / CMU_WALK)
    assert abs(raw.fps - 60.0) < 0.01
    h = raw.calibration().height_m
    a = unit_features(raw.positions, raw.fps, height_m=h)
    b = unit_features(raw.resample(30.0).positions, 30.0, height_m=h)
    assert np.allclose(a, b, atol=1e-12)


def test_invariant_to_heading_and_stage_position(walk):
    p = walk.positions
    h = walk.calibration().height_m
    base = unit_features(p, walk.fps, height_m=h)
    for yaw in (np.pi / 2, np.pi, -2.3):  # e.g. walking away from the camera instead of toward it
        turned = quat.rotate(quat.from_yaw(np.array(yaw)), p) + np.array([4.0, 0.0, -7.0])
        assert np.allclose(unit_features(turned, walk.fps, height_m=h), base, atol=1e-9)


def test_invariant_to_performer_size(walk):
    p = walk.positions
    h = walk.calibration().height_m
    base = unit_features(p, walk.fps, height_m=h)
    for k in (0.7, 1.35):
        scaled = walk.scaled(k)
        assert np.isclose(scaled.calibration().height_m, k * h)
        assert np.allclose(unit_features(scaled.positions, walk.fps, height_m=scaled.calibration().height_m), base, atol=1e-9)


def test_torso_relative_means_in_place_equals_travelling(walk):
    # take the travel out: the torso held over the origin on the floor plane
    p = walk.positions.copy()
    torso = p[:, PERFORMER_INDEX["torso"]] * np.array([1.0, 0.0, 1.0])
    in_place = p - torso[:, None, :]
    h = walk.calibration().height_m
    assert np.allclose(unit_features(in_place, walk.fps, height_m=h), unit_features(p, walk.fps, height_m=h), atol=1e-9)


def test_in_unit_turning_stays_visible(walk):
    # a turn inside the unit changes the features; one heading per unit, not per frame
    p = walk.positions[:10]
    h = walk.calibration().height_m
    yaw = np.linspace(0.0, 0.8, 10)
    turning = quat.rotate(quat.from_yaw(yaw)[:, None, :], p)
    assert not np.allclose(window_features(turning, 30.0, height_m=h), window_features(p, 30.0, height_m=h), atol=1e-3)
