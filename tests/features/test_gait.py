"""Gait analysis against the demo creature's declared footfall facts, and on constructed contacts."""

import numpy as np
import pytest

from creature_puppet.demo import demo_character, demo_gaits
from creature_puppet.features.gait import (
    body_size,
    body_speed,
    contact_joints,
    footfall_pattern,
    phase_error,
    stance_flags,
)


@pytest.mark.parametrize("gait", ["walk", "gallop"])
def test_measured_gait_matches_the_declared_one(gait):
    c = demo_character()
    facts = demo_gaits()[gait]
    a = c.animations[gait]
    p = a.global_positions(c.skeleton)[:-1]  # one cycle (closed loop)
    feet = contact_joints(c.skeleton, p)
    names = [c.skeleton.names[f] for f in feet]
    assert set(names) == set(facts.feet)
    ref = names.index(facts.feet[0])
    pattern = footfall_pattern(stance_flags(p[:, feet], a.fps, size=body_size(c), cyclic=True), reference=ref, cyclic=True)
    assert np.all(np.abs(pattern.duty_factor - facts.duty_factor) < 0.05)
    declared = np.array([facts.phase_of(n) for n in names]) - facts.phase_of(facts.feet[0])
    assert np.all(phase_error(pattern.phase_offset, declared) < 0.05)
    assert abs(body_speed(p, feet, a.fps) - facts.speed_m_s) < 0.05 * facts.speed_m_s


def test_footfall_pattern_known_answer():
    # 20-frame cycle, foot 0 down on frames 0-11 (duty 0.6), foot 1 the same shifted by 5 frames
    c = np.zeros((20, 2), dtype=bool)
    c[0:12, 0] = True
    c[:, 1] = np.roll(c[:, 0], 5)
    g = footfall_pattern(c, cyclic=True)
    assert np.allclose(g.duty_factor, 0.6) and np.isclose(g.phase_offset[1], 0.25)
    assert np.isclose(phase_error(0.95, 0.05), 0.1)
