"""Performer JSON/CSV files and the Kinect v1 (MSRC-12) reader, on real recordings."""

import json

import numpy as np
import pytest

from creature_puppet.core import InputError, PerformerMotion
from creature_puppet.core.conventions import LIMB_SEGMENTS, PERFORMER_INDEX
from creature_puppet.core.motion import resample_linear
from creature_puppet.io.performer import (
    csv_header,
    read_kinect_v1,
    read_performer,
    write_performer,
)

KINECT = ["kinect/msrc12_P1_1_1_p06.csv", "kinect/msrc12_P1_1_1_p19.csv"]


@pytest.fixture(scope="module")
def kinect_motion(data_root):
    return read_kinect_v1(data_root / KINECT[0])


@pytest.mark.parametrize("name", KINECT)
def test_kinect_recordings_load_as_plausible_people(data_root, name):
    m = read_performer(data_root / name)
    assert m.fps == 30.0
    stamps = np.array([float(line.split()[0]) for line in open(data_root / name)])
    tracked = np.array([any(float(x) != 0 for x in line.split()[1:]) for line in open(data_root / name)])
    span_s = (stamps[tracked][-1] - stamps[tracked][0]) * 1e-6  # microsecond stamps
    # resampled by timestamp over the tracked span (the source drops frames now and then)
    assert abs(m.duration_s - span_s) < 1.0 / 30.0
    i = PERFORMER_INDEX
    assert 1.2 < m.calibration().height_m < 2.0
    feet = np.minimum(m.positions[:, i["l_foot"], 1], m.positions[:, i["r_foot"], 1])
    assert abs(np.percentile(feet, 5)) < 1e-9  # grounded
    # the user faces the sensor (-Z in Kinect camera space)
    assert abs(abs(np.median(m.heading())) - np.pi) < 0.3
    # left joints are on the performer's left: +X when facing +Z, so -X here
    assert np.median(m.positions[:, i["l_shoulder"], 0] - m.positions[:, i["r_shoulder"], 0]) < 0
    # the data README says both hands go above the head in roughly 30 % of frames
    up = (m.positions[:, i["l_hand"], 1] > m.positions[:, i["head"], 1]) & (
        m.positions[:, i["r_hand"], 1] > m.positions[:, i["head"], 1]
    )
    assert 0.1 < up.mean() < 0.5


def test_kinect_bone_lengths_are_noisy_but_bounded(kinect_motion):
    # Kinect v1 skeletons are not rigid; the spread must still be a few centimetres
    for a, b in LIMB_SEGMENTS:
        length = np.linalg.norm(kinect_motion.joint(a) - kinect_motion.joint(b), axis=-1)
        assert 0.15 < np.median(length) < 0.6
        assert np.std(length) < 0.05


@pytest.mark.parametrize("suffix", [".json", ".csv"])
def test_round_trip(tmp_path, kinect_motion, suffix):
    labels = tuple("a" if k < 100 else "b" for k in range(kinect_motion.n_frames))
    m = PerformerMotion(kinect_motion.positions, kinect_motion.fps, "k", labels)
    path = tmp_path / f"perf{suffix}"
    write_performer(path, m)
    back = read_performer(path)
    assert back.n_frames == m.n_frames and back.fps == m.fps
    assert np.abs(back.positions - m.positions).max() <= 1e-6
    assert back.labels == labels


def test_jittery_csv_is_resampled_by_timestamp(tmp_path, kinect_motion):
    rng = np.random.default_rng(0)
    n = 200
    t = np.arange(n) / 120.0 + rng.uniform(-0.002, 0.002, n)  # a jittery 120 Hz source
    t[0] = 0.0
    # a joint moving linearly in time: resampling by timestamp must recover it exactly
    pos = np.broadcast_to(kinect_motion.positions[0], (n, 15, 3)).copy()
    pos[:, :, 0] += 2.0 * t[:, None]
    path = tmp_path / "jitter.csv"
    with open(path, "w") as f:
        f.write(",".join(csv_header()) + "\n")
        for k in range(n):
            f.write(",".join([f"{t[k]:.6f}"] + [f"{v:.6f}" for v in pos[k].ravel()]) + "\n")
    m = read_performer(path, fps=30.0)
    assert m.fps == 30.0
    expect = kinect_motion.positions[0, :, 0] + 2.0 * np.arange(m.n_frames)[:, None] / 30.0
    assert np.abs(m.positions[:, :, 0] - expect).max() < 1e-5


def test_resample_by_time_rejects_non_increasing_times():
    with pytest.raises(ValueError, match="increasing"):
        resample_linear(np.zeros((3, 2)), None, 30.0, times=np.array([0.0, 0.1, 0.1]))


def test_bad_json_names_file_and_field(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({"format": "creature-puppet/performer", "version": 1, "fps": 30,
                             "joints": ["head"], "positions": []}))
    with pytest.raises(InputError, match=r"bad\.json: joints"):
        read_performer(p)
    p.write_text("{ not json")
    with pytest.raises(InputError, match=r"bad\.json:1: not valid JSON"):
        read_performer(p)


def test_bad_csv_names_line(tmp_path, kinect_motion):
    p = tmp_path / "bad.csv"
    write_performer(p, kinect_motion.slice(0, 5))
    lines = p.read_text().splitlines()
    cells = lines[3].split(",")
    cells[7] = "oops"
    lines[3] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"bad\.csv:4: column 'torso_x' is not a number"):
        read_performer(p)
    p.write_text("time,head_x\n0,1\n")
    with pytest.raises(InputError, match=r"bad\.csv:1: header lacks columns"):
        read_performer(p)


def test_unknown_suffix_and_missing_file(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_performer(tmp_path / "nope.json")
    p = tmp_path / "x.txt"
    p.write_text("hi")
    with pytest.raises(InputError, match="unknown performer format"):
        read_performer(p)


def test_upright_height_does_not_depend_on_the_pose(data_root):
    # one rig per dataset: every clip, hunched or dashing, gives the same upright height
    for pattern, expect in (("human/bandai/dataset-1_dash_*.bvh", 1.30), ("human/bandai/dataset-1_walk_sad_*.bvh", 1.30),
                            ("human/cmu/cmu_02_06_*.bvh", 1.58)):
        for path in sorted(data_root.glob(pattern)):
            m = read_performer(path)
            assert abs(m.upright_height() - expect) < 0.03, path.name
            # a percentile of the head over the feet under-reads clips without an upright frame; this one does not
            i = PERFORMER_INDEX
            feet = np.minimum(m.positions[:, i["l_foot"], 1], m.positions[:, i["r_foot"], 1])
            assert m.upright_height() >= np.percentile(m.positions[:, i["head"], 1] - feet, 95) - 0.05
