"""The performer calibration and the rotations about +Y, on known answers and real clips."""

import numpy as np
import pytest

from creature_puppet.core import quat
from creature_puppet.core.calibration import PerformerCalibration, reference_scale, upright_height
from creature_puppet.core.conventions import PERFORMER_INDEX, REFERENCE_HEIGHT_M
from creature_puppet.core.geometry import (
    from_facing,
    heading_direction,
    heading_from_positions,
    mean_heading,
    rotate_y,
    to_facing,
)
from creature_puppet.core.motion import interpolate_frames, resample_linear
from creature_puppet.io.performer import read_performer


def test_rotate_y_matches_the_quaternion_rotation_and_inverts():
    rng = np.random.default_rng(0)
    v = rng.normal(size=(7, 4, 3))
    yaw = rng.uniform(-np.pi, np.pi, size=7)
    expect = quat.rotate(quat.from_yaw(yaw)[:, None, :], v)
    assert np.allclose(rotate_y(v, yaw), expect)
    assert np.allclose(from_facing(to_facing(v, yaw), yaw), v)
    assert np.allclose(rotate_y(v, 0.3), quat.rotate(quat.from_yaw(np.array(0.3)), v))  # a scalar broadcasts
    # the heading's own direction goes to +Z in its facing frame
    assert np.allclose(to_facing(heading_direction(yaw), yaw), [0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="batch axes"):
        rotate_y(np.zeros((3, 3)), np.zeros((3, 2)))


def test_mean_heading_is_the_heading_of_the_summed_side_vectors(data_root):
    m = read_performer(data_root / "human/cmu/cmu_07_06_walk.bvh")
    w = np.stack([m.positions[a:a + 10] for a in range(0, 100, 10)])
    h = mean_heading(w)
    per_frame = heading_from_positions(w)  # (10, 10)
    assert np.all(np.abs((h - per_frame.mean(axis=1) + np.pi) % (2 * np.pi) - np.pi) < 0.1)


def test_calibration_from_frames_and_explicit():
    pose = np.zeros((1, 15, 3))
    i = PERFORMER_INDEX
    for side, x in (("l", 0.1), ("r", -0.1)):
        pose[0, i[f"{side}_hip"]] = [x, 0.95, 0]
        pose[0, i[f"{side}_knee"]] = [x, 0.5, 0]
        pose[0, i[f"{side}_foot"]] = [x, 0.08, 0]
    pose[0, i["torso"]] = [0.3, 1.2, -0.4]
    cal = PerformerCalibration.from_frames(pose)
    assert np.isclose(cal.height_m, 1.62 * 0.87)
    assert np.allclose(cal.origin, [0.3, 0.08, -0.4]) and np.isclose(cal.floor_m, 0.08)
    assert np.isclose(cal.scale, reference_scale(cal.height_m))
    assert np.allclose(cal.normalise(pose), pose * cal.scale)
    explicit = PerformerCalibration(height_m=1.479)
    assert explicit.origin is None and explicit.floor_m == 0.0
    assert np.isclose(explicit.scale, REFERENCE_HEIGHT_M * 0.87 / 1.479)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="height_m"):
            PerformerCalibration(height_m=bad)
    with pytest.raises(ValueError, match="origin"):
        PerformerCalibration(height_m=1.5, origin=[0.0, 0.0])
    with pytest.raises(ValueError, match="frames"):
        PerformerCalibration.from_frames(np.zeros((0, 15, 3)))


@pytest.mark.parametrize("files", [
    ["human/cmu/cmu_02_01_walk.bvh", "human/cmu/cmu_02_03_run_jog.bvh", "human/cmu/cmu_02_05_punch_strike.bvh",
     "human/cmu/cmu_02_06_bend_over_scoop_rise_lift_arm.bvh"],
    ["human/bandai/dataset-1_walk_normal_001.bvh", "human/bandai/dataset-1_bow_normal_001.bvh",
     "human/bandai/dataset-1_walk_old_001.bvh", "human/bandai/dataset-1_dash_normal_001.bvh"],
])
def test_calibration_is_stable_across_the_clips_and_poses_of_one_subject(data_root, files):
    # the clips of one rig: a walk, a run, a bow and a bend to the floor calibrate alike, and so
    # does every one-second window of them (the bow and the scoop have no upright frame)
    heights = []
    for f in files:
        p = read_performer(data_root / f).positions
        heights.append(PerformerCalibration.from_frames(p).height_m)
        step = max(1, p.shape[0] // 8)
        windows = [upright_height(p[a:a + 30]) for a in range(0, max(1, p.shape[0] - 29), step)]
        assert np.ptp(windows) < 0.01, f
    assert np.ptp(heights) < 0.01


def test_one_resampler_for_uniform_and_stamped_samples():
    rng = np.random.default_rng(1)
    v = rng.normal(size=(31, 2, 3))
    uniform = resample_linear(v, 30.0, 50.0)
    stamped = resample_linear(v, None, 50.0, times=np.arange(31) / 30.0 + 5.0)
    assert uniform.shape == stamped.shape == (51, 2, 3) and np.allclose(uniform, stamped)
    # jittered stamps: every new sample lies on the segment between its two neighbours
    t = np.cumsum(rng.uniform(0.02, 0.05, size=31))
    out = resample_linear(v[:, 0, 0], None, 30.0, times=t)
    s = t[0] + np.arange(out.size) / 30.0
    assert np.allclose(out, np.interp(s, t, v[:, 0, 0]))
    assert np.allclose(interpolate_frames(v, np.array([0.0, 2.5, 40.0])), [v[0], 0.5 * (v[2] + v[3]), v[-1]])
    with pytest.raises(ValueError, match="not both"):
        resample_linear(v, 30.0, 50.0, times=np.arange(31) / 30.0)
