"""The evaluation's measures on constructed cases with known answers."""

import numpy as np

from creature_puppet.core.conventions import LIMB_SEGMENTS, PERFORMER_INDEX
from creature_puppet.evaluation.metrics import (
    confusion_matrix,
    designed_step_limits,
    facing_frame,
    follow_correlations,
    limb_cosines,
    nearest_designed_distance,
    pop_ticks,
    skate_speeds,
    step_stats,
    transition_latencies,
    unit_truths,
)


def designed_cycle(n=30, n_dofs=3):
    t = np.arange(n) / n
    return np.stack([np.sin(2 * np.pi * t) * (k + 1) for k in range(n_dofs)], axis=1)


def test_designed_limits_and_a_planted_pop():
    cyc = designed_cycle()
    span = np.array([2.0, 4.0, 6.0])
    active = np.ones(3, bool)
    step, accel, max_step, _ = designed_step_limits([cyc], span, active)
    assert np.allclose(step, np.abs(np.diff(np.vstack([cyc, cyc[:1]]), axis=0)).max(0) / span)
    assert np.isclose(max_step, step.max())
    # the designed motion itself never pops; a jump of a third of the range at tick 57 does
    perf = np.tile(cyc, (3, 1))
    assert pop_ticks(perf, span, step, active).size == 0
    perf[57:, 1] += 4.0 / 3.0
    assert pop_ticks(perf, span, step, active).tolist() == [57]
    # an inactive DOF is not looked at
    assert pop_ticks(perf, span, step, np.array([True, False, True])).size == 0
    s = step_stats(perf, span, active)
    assert 1.0 / 3.0 - step[1] <= s["step_max"] <= 1.0 / 3.0 + step[1]


def test_new_pose_share_known_answer():
    designed = designed_cycle(n=20)
    span = np.full(3, 2.0)
    rng = np.random.default_rng(0)
    on = designed[rng.integers(0, 20, 50)]
    off = on + np.array([0.4, 0.0, 0.0])  # 0.2 of the range on one of three DOFs: RMS 0.2 / sqrt(3)
    d = nearest_designed_distance(np.vstack([on, off]), designed, span, np.ones(3, bool))
    assert np.allclose(d[:50], 0.0, atol=1e-6)
    assert np.mean(d > 0.05) == 0.5
    # the masked distance only looks at the masked DOFs
    d2 = nearest_designed_distance(off, designed, span, np.array([False, True, True]))
    assert np.allclose(d2, 0.0, atol=1e-6)


def test_follow_correlation():
    n = 60
    rng = np.random.default_rng(1)
    perf = np.zeros((n, 15, 3))
    perf[:, PERFORMER_INDEX["l_shoulder"], 0] = 0.2  # facing +Z
    perf[:, PERFORMER_INDEX["r_shoulder"], 0] = -0.2
    perf[:, PERFORMER_INDEX["l_hip"], 0] = 0.1
    perf[:, PERFORMER_INDEX["r_hip"], 0] = -0.1
    perf[:, PERFORMER_INDEX["l_hand"], 1] = np.sin(np.arange(n) / 5)
    dofs = np.stack([2 * perf[:, PERFORMER_INDEX["l_hand"], 1] + 1, np.ones(n), rng.normal(size=n)], axis=1)
    r = follow_correlations(dofs, perf, [("l_hand",), ("l_hand",), ("r_hand",)], np.array([0, 1, 2]))
    assert np.isclose(r[0], 1.0) and r[1] == 0.0 and np.isnan(r[2])  # r_hand never moves


def test_latency_known_answer():
    truth = ["non_cyclic"] * 20 + ["walk"] * 30 + ["non_cyclic"] * 20
    n = len(truth)
    walk = np.zeros(n, bool)
    walk[27:52] = True
    non = ~walk
    ev = transition_latencies(truth, {"walk": walk, "non_cyclic": non}, grace=10)
    by = {(e["label"], e["onset"]): e for e in ev}
    assert by[("walk", 20)]["latency_frames"] == 7
    assert by[("non_cyclic", 50)]["latency_frames"] == 2
    assert by[("non_cyclic", 0)]["from_start"] and by[("non_cyclic", 0)]["latency_frames"] == 0
    never = transition_latencies(truth, {"walk": np.zeros(n, bool)}, grace=10)
    assert never[0]["latency_frames"] is None


def test_units_and_confusion():
    truth = ["walk"] * 15 + ["non_cyclic"] * 15
    units = unit_truths(truth, 10)
    assert units == [(9, "walk"), (19, None), (29, "non_cyclic")]
    truths, conf = confusion_matrix([("walk", "walk"), ("walk", "non_cyclic"), ("non_cyclic", "non_cyclic")],
                                    ["non_cyclic", "walk"])
    assert truths == ["non_cyclic", "walk"] and conf.tolist() == [[1, 0], [1, 1]]


def test_limb_cosines_in_the_facing_frames():
    rng = np.random.default_rng(2)
    perf = rng.normal(size=(10, 15, 3))
    heading = rng.uniform(-np.pi, np.pi, 10)
    # the same body turned by another heading agrees everywhere once both are in their facing frames
    c, s = np.cos(1.0), np.sin(1.0)
    turned = perf.copy()
    turned[..., 0] = c * perf[..., 0] + s * perf[..., 2]
    turned[..., 2] = -s * perf[..., 0] + c * perf[..., 2]
    segs = [(PERFORMER_INDEX[a], PERFORMER_INDEX[b], PERFORMER_INDEX[a], PERFORMER_INDEX[b]) for a, b in LIMB_SEGMENTS]
    assert np.allclose(limb_cosines(perf, turned, heading, heading + 1.0, segs), 1.0)
    mirrored = perf.copy()
    mirrored[..., 1] *= -1
    assert np.all(limb_cosines(perf, perf, heading, heading, segs) > limb_cosines(perf, mirrored, heading, heading, segs) - 1e-12)
    f = facing_frame(np.array([[[np.sin(0.3), 0.0, np.cos(0.3)]]]), np.array([0.3]))
    assert np.allclose(f, [[[0.0, 0.0, 1.0]]])


def test_skate_speeds_of_planted_feet():
    n = 20
    p = np.zeros((n, 2, 3))
    p[:, 1, 2] = np.arange(n) * 0.1  # foot 1 slides at 3 units/s
    planted = np.ones((n, 2), bool)
    v = skate_speeds(p, planted, 30.0)
    assert v.shape == (2 * n,) and np.allclose(v.reshape(n, 2)[:, 0], 0.0) and np.allclose(v.reshape(n, 2)[:, 1], 3.0)
