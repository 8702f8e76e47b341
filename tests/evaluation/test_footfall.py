"""Stance detection and Hildebrand's measures against known answers: constructed feet, the demo
creature's declared gaits, and the real Fox walk (where a low-and-slow contact rule fails)."""

import numpy as np
import pytest

from creature_puppet.demo import demo_character, demo_gaits
from creature_puppet.evaluation import body_size, footfall_pattern, pattern_errors, select_feet, stance_flags
from creature_puppet.features.gait import phase_error
from creature_puppet.io.assets import load_character


def constructed_feet(n=40, duty=0.6, offsets=(0.0, 0.25), stride=1.0, lift=0.2):
    """Feet of an in-place cycle: planted (height 0) and moving backward at a constant speed for
    ``duty`` of the cycle, then swinging forward along a sine arc."""
    t = np.arange(n) / n
    feet = []
    for off in offsets:
        ph = (t - off) % 1.0
        stance = ph < duty
        u = np.where(stance, ph / duty, (ph - duty) / (1 - duty))
        z = np.where(stance, stride * (0.5 - u), stride * (u - 0.5))
        y = np.where(stance, 0.0, lift * np.sin(np.pi * u))
        feet.append(np.stack([np.zeros(n), y, z], axis=1))
    return np.stack(feet, axis=1)


def test_constructed_cycle_known_duty_and_phase():
    p = constructed_feet(n=40, duty=0.6, offsets=(0.0, 0.25))
    st = stance_flags(p, 30.0, size=1.0, cyclic=True)
    fp = footfall_pattern(st, cyclic=True)
    assert np.allclose(fp.duty_factor, 0.6, atol=1.5 / 40)
    assert phase_error(fp.phase_offset[1], 0.25) <= 1.5 / 40
    assert fp.period_frames == 40


def test_stream_of_the_cycle_gives_the_same_pattern():
    p = np.concatenate([constructed_feet(n=30, duty=0.7, offsets=(0.0, 0.5))] * 5)
    st = stance_flags(p, 30.0, size=1.0)
    fp = footfall_pattern(st)
    assert np.allclose(fp.duty_factor, 0.7, atol=0.05)
    assert phase_error(fp.phase_offset[1], 0.5) <= 0.02
    assert fp.period_frames == 30


def test_pattern_known_answer_and_errors():
    # 20-frame cycle, foot 0 down on frames 0-11 (duty 0.6), foot 1 the same shifted by 5 frames
    c = np.zeros((20, 2), dtype=bool)
    c[0:12, 0] = True
    c[:, 1] = np.roll(c[:, 0], 5)
    cyc = footfall_pattern(c, cyclic=True)
    assert np.allclose(cyc.duty_factor, 0.6) and np.isclose(cyc.phase_offset[1], 0.25)
    stream = footfall_pattern(np.tile(c, (4, 1)))
    assert np.isclose(stream.phase_offset[1], 0.25) and stream.period_frames == 20
    other = footfall_pattern(np.stack([c[:, 0], np.roll(c[:, 0], 10)], axis=1), cyclic=True)
    de, pe = pattern_errors(other, cyc)
    assert np.allclose(de, 0.0) and np.isclose(pe[1], 0.25) and pe[0] == 0.0
    never = footfall_pattern(np.stack([c[:, 0], np.ones(20, bool)], axis=1), cyclic=True)
    assert np.isnan(never.phase_offset[1]) and pattern_errors(never, cyc)[1][1] == 0.5


def test_one_frame_blips_are_removed():
    p = constructed_feet(n=40, duty=0.5, offsets=(0.0,))
    p[30, 0, 1] = 0.0  # the swinging foot touches the floor for one frame
    st = stance_flags(p, 30.0, size=1.0, cyclic=True)
    assert footfall_pattern(st, cyclic=True).n_touchdowns[0] == 1


@pytest.mark.parametrize("gait", ["walk", "gallop"])
def test_demo_creature_declared_facts(gait):
    c = demo_character()
    facts = demo_gaits()[gait]
    p = c.animations[gait].global_positions(c.skeleton)[:-1]  # one cycle (closed loop)
    feet = select_feet(c, c.animations["walk"].global_positions(c.skeleton))
    names = [c.skeleton.names[f] for f in feet]
    assert set(names) == set(facts.feet)
    st = stance_flags(p[:, feet], c.animations[gait].fps, size=body_size(c), cyclic=True)
    ref = names.index(facts.feet[0])
    fp = footfall_pattern(st, reference=ref, cyclic=True)
    assert np.all(np.abs(fp.duty_factor - facts.duty_factor) < 0.05)
    declared = np.array([facts.phase_of(n) for n in names]) - facts.phase_of(facts.feet[0])
    assert np.all(phase_error(fp.phase_offset, declared) < 0.05)


def test_fox_walk_has_a_plausible_footfall(data_root):
    # a low-and-slow contact rule (the former features.gait.foot_contacts) gave duty 0.18-0.32 here; the fox walks a lateral-sequence walk
    fox = load_character("characters/Fox.glb", data_root)
    walk = fox.animation("Walk")
    p = walk.global_positions(fox.skeleton)[:-1]
    feet = select_feet(fox, p)
    assert len(feet) == 4
    fp = footfall_pattern(stance_flags(p[:, feet], walk.fps, size=body_size(fox), cyclic=True), cyclic=True)
    assert np.all((fp.duty_factor >= 0.35) & (fp.duty_factor <= 0.75))
    assert np.all(fp.n_touchdowns == 1)
    # every foot touches down at its own time (no two feet together): a four-beat walk
    assert np.min(phase_error(fp.phase_offset[:, None], fp.phase_offset[None, :]) + np.eye(4)) >= 0.1


def test_helper_bones_are_not_feet(data_root):
    wolf = load_character("characters/quaternius_Wolf.glb", data_root)
    gallop = wolf.animation("Gallop").global_positions(wolf.skeleton)
    names = {wolf.skeleton.names[f] for f in select_feet(wolf, gallop)}
    assert names == {"FF.L", "FF.R", "FFB.L", "FFB.R"}  # not Body or the IK pole targets
