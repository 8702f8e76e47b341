"""The evaluation's performances: truth per frame, joined clips."""

from pathlib import Path

import numpy as np
import pytest

from creature_puppet.core.motion import PerformerMotion, heading_from_positions
from creature_puppet.demo import demo_performer_clip
from creature_puppet.evaluation import join_clips, load_clip, parse_clip
from creature_puppet.evaluation.data import spec_clip_files
from creature_puppet.evaluation.performances import DEFAULT_CLIPS
from creature_puppet.io.spec import load_spec

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def turned(m: PerformerMotion, yaw: float) -> PerformerMotion:
    p = m.positions.copy()
    c, s = np.cos(yaw), np.sin(yaw)
    p[..., 0], p[..., 2] = c * m.positions[..., 0] + s * m.positions[..., 2], -s * m.positions[..., 0] + c * m.positions[..., 2]
    return PerformerMotion(p + np.array([3.0, 0.0, -2.0]), m.fps, m.name, m.labels)


def test_join_aligns_heading_and_position_and_switches_truth_mid_fade():
    walk = demo_performer_clip("walk", 3.0)
    wave = turned(demo_performer_clip("wave", 2.0), 1.2)  # elsewhere in the room, facing elsewhere
    joined, bounds = join_clips([walk, wave], fade_s=0.3)
    F = 9
    assert joined.n_frames == walk.n_frames + wave.n_frames - F
    assert bounds == [(0, walk.n_frames - F + F // 2), (walk.n_frames - F + F // 2, joined.n_frames)]
    a = bounds[1][0]
    assert joined.labels[a - 1] == "walk" and joined.labels[a] == "wave"
    h = np.unwrap(heading_from_positions(joined.positions))
    assert np.abs(np.diff(h)).max() < 0.05  # no jump in heading at the join
    step = np.linalg.norm(np.diff(joined.positions, axis=0), axis=2).max(axis=1)
    assert step[a - F:a + F].max() <= 1.5 * np.percentile(step, 99)  # nor in position


def test_mixed_clip_truth_follows_the_torso_speed(data_root):
    c = load_clip("human/cmu/cmu_06_02_walk_forward_dribble.bvh", data_root)
    labels = np.array(c.motion.labels)
    assert set(labels) == {"walk", "dribble"}
    walking = np.flatnonzero(labels == "walk")
    # CMU 06_02: dribbling in place for 1.6 s, then walking forward for about 3.7 s, then standing
    assert 40 <= walking[0] <= 60 and walking[-1] < c.motion.n_frames - 10 and 95 <= walking.size <= 130
    assert np.all(np.diff(walking) == 1)  # one walk, no flicker


def test_default_clips_are_in_no_spec():
    named = set()
    for f in EXAMPLES.glob("*.toml"):
        named |= spec_clip_files(load_spec(f))
    files = set()
    for e in DEFAULT_CLIPS:
        c = parse_clip(e)
        files |= {p.file for p in c.pieces} if c.pieces else {c.file}
    assert not files & named


def test_bad_entries_name_the_problem():
    with pytest.raises(ValueError, match="unknown key 'fiel'"):
        parse_clip({"name": "x", "fiel": "a.bvh"})
    with pytest.raises(ValueError, match="exactly one of"):
        parse_clip({"name": "x"})
