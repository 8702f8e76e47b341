"""FK, DOF conversions, resampling and heading on small cases with known answers."""

import numpy as np
import pytest

from creature_puppet.core import (
    CharacterMotion,
    DofTable,
    PerformerMotion,
    SkeletalAnimation,
    Skeleton,
    forward_kinematics,
    global_matrices,
    quat,
)
from creature_puppet.core.conventions import PERFORMER_INDEX, PERFORMER_JOINTS, PERFORMER_PARENTS


def chain(n=3, length=1.0):
    return Skeleton(
        names=tuple(f"j{i}" for i in range(n)),
        parents=np.arange(-1, n - 1),
        rest_translations=np.array([[0.0, 0.0, 0.0]] + [[0.0, length, 0.0]] * (n - 1)),
        rest_rotations=quat.identity((n,)),
    )


def test_fk_known_answer_chain_bent_90_degrees():
    sk = chain(3)
    lr = quat.identity((3,))
    lr[1] = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), np.pi / 2)  # bend at the middle joint
    gr, gp = sk.forward_kinematics(lr)
    assert np.allclose(gp, [[0, 0, 0], [0, 1, 0], [-1, 1, 0]])
    assert np.isclose(quat.angle(gr[2]), np.pi / 2)


def test_fk_batched_equals_single_and_matches_matrices():
    rng = np.random.default_rng(0)
    sk = Skeleton(
        names=tuple("abcdef"),
        parents=np.array([-1, 0, 1, 1, 0, 4]),
        rest_translations=rng.normal(size=(6, 3)),
        rest_rotations=quat.normalize(rng.normal(size=(6, 4))),
    )
    lr = quat.normalize(rng.normal(size=(10, 6, 4)))
    lt = rng.normal(size=(10, 6, 3))
    gr, gp = sk.forward_kinematics(lr, lt)
    for f in range(10):
        gr1, gp1 = forward_kinematics(sk.parents, lr[f], lt[f])
        assert np.allclose(gr1, gr[f]) and np.allclose(gp1, gp[f])
    m = global_matrices(sk.parents, lr, lt)
    assert np.allclose(m[..., :3, 3], gp)
    assert np.allclose(m[..., :3, :3], quat.to_matrix(gr))


def test_fk_uniform_scale_scales_children():
    sk = chain(3)
    scales = np.ones((3, 3))
    scales[0] = 2.0
    _, gp = forward_kinematics(sk.parents, sk.rest_rotations, sk.rest_translations, scales)
    assert np.allclose(gp[:, 1], [0, 2, 4])


def test_skeleton_rejects_children_before_parents():
    with pytest.raises(ValueError, match="parent"):
        Skeleton(names=("a", "b"), parents=np.array([1, -1]), rest_translations=np.zeros((2, 3)),
                 rest_rotations=quat.identity((2,)))


def test_dof_round_trip_and_table():
    rng = np.random.default_rng(1)
    sk = chain(4)
    sk = Skeleton(sk.names, sk.parents, sk.rest_translations, quat.normalize(rng.normal(size=(4, 4))))
    n = 25
    rv = np.cumsum(rng.normal(scale=0.05, size=(n, 4, 3)), axis=0)
    lr = quat.mul(sk.rest_rotations, quat.from_rotvec(rv))
    lt = np.broadcast_to(sk.rest_translations, (n, 4, 3)).copy()
    lt[:, 0] += rng.normal(size=(n, 3))
    anim = SkeletalAnimation("a", 30.0, lr, lt)
    table = DofTable.for_skeleton(sk, [anim])
    assert table.n_dofs == 4 * 3 + 3
    assert table.names[-3:] == ("j0.tx", "j0.ty", "j0.tz")
    motion = CharacterMotion.from_animation(sk, table, anim)
    assert np.allclose(motion.dofs[:, :12].reshape(n, 4, 3), rv, atol=1e-9)
    back = motion.to_animation(sk)
    assert np.allclose(back.global_positions(sk), anim.global_positions(sk), atol=1e-9)
    assert np.all(motion.dofs >= table.lower) and np.all(motion.dofs <= table.upper)
    assert table.active.all()
    assert np.allclose(motion.root_translation(sk), lt[:, 0])


def test_dof_inactive_when_joint_never_moves():
    sk = chain(3)
    n = 10
    lr = quat.identity((n, 3))
    lr[:, 1] = quat.from_axis_angle(np.array([1.0, 0, 0]), np.linspace(0, 1, n))
    table = DofTable.for_skeleton(sk, [SkeletalAnimation("a", 30, lr, np.broadcast_to(sk.rest_translations, (n, 3, 3)))])
    active = dict(zip(table.names, table.active, strict=False))
    assert active["j1.rx"] and not active["j1.ry"] and not active["j0.rx"] and not active["j2.rz"]


def test_rotation_dofs_continuous_past_pi():
    sk = chain(2)
    n = 40
    angles = np.linspace(0, 1.8 * np.pi, n)
    lr = quat.identity((n, 2))
    lr[:, 1] = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), angles)
    anim = SkeletalAnimation("spin", 30, lr, np.broadcast_to(sk.rest_translations, (n, 2, 3)))
    table = DofTable.for_skeleton(sk, [anim])
    d = CharacterMotion.from_animation(sk, table, anim).dofs
    assert np.abs(np.diff(d, axis=0)).max() < 0.2
    assert np.allclose(d[:, 5], angles)


def standing_pose():
    p = {
        "head": [0, 1.6, 0], "neck": [0, 1.45, 0], "torso": [0, 1.2, 0],
        "l_shoulder": [0.2, 1.42, 0], "l_elbow": [0.25, 1.15, 0], "l_hand": [0.27, 0.9, 0],
        "r_shoulder": [-0.2, 1.42, 0], "r_elbow": [-0.25, 1.15, 0], "r_hand": [-0.27, 0.9, 0],
        "l_hip": [0.1, 0.95, 0], "l_knee": [0.1, 0.5, 0], "l_foot": [0.1, 0.08, 0],
        "r_hip": [-0.1, 0.95, 0], "r_knee": [-0.1, 0.5, 0], "r_foot": [-0.1, 0.08, 0],
    }  # fmt: skip
    return np.array([p[j] for j in PERFORMER_JOINTS], dtype=float)


def test_performer_heading_height_ground_and_resample():
    pose = standing_pose()
    theta = np.linspace(-2.5, 2.5, 11)
    rot = quat.from_yaw(theta)
    pos = quat.rotate(rot[:, None, :], pose[None])
    m = PerformerMotion(pos, fps=30.0)
    assert np.allclose(m.heading(), theta)  # +X is the performer's left, so facing +Z at 0
    assert np.isclose(m.calibration().height_m, 1.62 * (0.45 + 0.42))  # leg length x LEG_TO_UPRIGHT_HEIGHT
    g = m.grounded()
    assert np.isclose(g.positions[:, PERFORMER_INDEX["l_foot"], 1].min(), 0.0)
    r = PerformerMotion(pos, fps=30.0).resample(60.0)
    assert r.n_frames == 21 and np.allclose(r.positions[::2], pos)
    assert np.isclose(r.duration_s, m.duration_s)


def test_performer_rejects_bad_shapes():
    with pytest.raises(ValueError, match=r"\(n_frames, 15, 3\)"):
        PerformerMotion(np.zeros((4, 14, 3)), fps=30)
    with pytest.raises(ValueError, match="fps"):
        PerformerMotion(np.zeros((4, 15, 3)), fps=0)


def test_performer_parents_are_the_spec_tree():
    names = dict(zip(PERFORMER_JOINTS, PERFORMER_PARENTS, strict=False))
    assert names["torso"] == -1
    assert PERFORMER_JOINTS[names["l_foot"]] == "l_knee"
    assert PERFORMER_JOINTS[names["l_shoulder"]] == "neck"
    assert PERFORMER_JOINTS[names["head"]] == "neck"
