"""Pose features: declared widths, heading and size invariance, known answers, on a real recording."""

import numpy as np
import pytest

from creature_puppet.core import quat
from creature_puppet.core.conventions import PERFORMER_INDEX
from creature_puppet.features import PoseFeatureSpec, pose_features
from creature_puppet.features.pose import TIME_SCALE_S
from creature_puppet.io.performer import read_performer


@pytest.fixture(scope="module")
def kinect(data_root):
    return read_performer(data_root / "kinect/msrc12_P1_1_1_p19.csv").slice(0, 300)


def test_spec_widths_and_names():
    spec = PoseFeatureSpec()
    assert spec.marker_width == 38 + 38 + 38 + 45 + 28 == 187
    assert spec.n_features == 15 * 187
    assert len(set(spec.names)) == spec.n_features
    assert "l_hand.root_pos.y" in spec.names and "sq(l_hand.vel.x)" in spec.names
    assert "dot(l_hand.disp_parent,l_hand.vel)" in spec.names
    assert "mul(l_hand.height,l_hand.angle)" in spec.names
    # 10 vector families x 3 directional components per marker
    assert int(np.count_nonzero(np.linalg.norm(spec.directions, axis=1))) == 15 * 30
    small = PoseFeatureSpec(markers=("l_hand", "l_elbow"), kernels=False)
    assert small.n_features == 76 and set(small.marker_of) == {PERFORMER_INDEX["l_hand"], PERFORMER_INDEX["l_elbow"]}


def test_heading_invariance_on_real_motion(kinect):
    p = kinect.positions
    root0 = p[0, PERFORMER_INDEX["torso"]] * np.array([1, 0, 1])
    turned = quat.rotate(quat.from_yaw(np.array(1.1)), p - root0) + root0 + np.array([3.0, 0.0, -2.0])
    a = pose_features(p, kinect.fps)
    b = pose_features(turned, kinect.fps)
    assert np.allclose(a, b, atol=1e-8)


def test_size_normalisation(kinect):
    p = kinect.positions
    h = kinect.calibration().height_m
    a = pose_features(p, kinect.fps, height_m=h)
    b = pose_features(p * 0.6, kinect.fps, height_m=h * 0.6)
    assert np.allclose(a, b, atol=1e-8)


def test_known_answers_on_a_translating_pose(kinect):
    # the first real pose carried forward (+Z, the facing direction after turning) at 1.5 m/s
    pose = kinect.positions[0]
    n = 20
    facing = kinect.heading()[0]
    pose = quat.rotate(quat.from_yaw(np.array(-facing)), pose)
    p = pose[None] + np.arange(n)[:, None, None] / 30.0 * np.array([0.0, 0.0, 1.5])
    X = pose_features(p, 30.0, PoseFeatureSpec(kernels=False))
    spec = PoseFeatureSpec(kernels=False)
    col = {n: k for k, n in enumerate(spec.names)}
    assert np.allclose(X[:, col["l_hand.vel.z"]], 1.5 * TIME_SCALE_S)
    assert np.allclose(X[:, col["l_hand.vel.x"]], 0.0, atol=1e-9)
    assert np.allclose(X[:, col["l_hand.acc.z"]], 0.0, atol=1e-9)
    assert np.allclose(X[:, col["head.height"]], p[:, PERFORMER_INDEX["head"], 1])
    i = PERFORMER_INDEX
    d = np.linalg.norm(p[:, i["l_hand"]] - p[:, i["head"]], axis=-1)
    assert np.allclose(X[:, col["l_hand.dist_head"]], d)
    # left of the body is +x of the facing frame
    assert np.all(X[:, col["l_shoulder.root_pos.x"]] > 0)


def test_kernels_are_functions_of_the_base(kinect):
    spec = PoseFeatureSpec(markers=("r_hand",))
    X = pose_features(kinect.positions, kinect.fps, spec)
    col = {n: k for k, n in enumerate(spec.names)}
    assert np.allclose(X[:, col["sq(r_hand.vel.y)"]], X[:, col["r_hand.vel.y"]] ** 2)
    assert np.allclose(X[:, col["exp(r_hand.height)"]], np.exp(X[:, col["r_hand.height"]]))
    dot = sum(X[:, col[f"r_hand.root_pos.{a}"]] * X[:, col[f"r_hand.vel.{a}"]] for a in "xyz")
    assert np.allclose(X[:, col["dot(r_hand.root_pos,r_hand.vel)"]], dot)
    assert np.allclose(X[:, col["mul(r_hand.height,r_hand.dist_head)"]],
                       X[:, col["r_hand.height"]] * X[:, col["r_hand.dist_head"]])


def test_room_position_is_not_mappable():
    spec = PoseFeatureSpec(markers=("l_hand",))
    names = np.array(spec.names)
    blocked = set(names[~spec.mappable])
    assert {"l_hand.pos.x", "l_hand.pos.z", "sq(l_hand.pos.x)", "exp(l_hand.pos.z)", "dot(l_hand.pos,l_hand.vel)"} <= blocked
    assert "l_hand.pos.y" not in blocked and "dot(l_hand.root_pos,l_hand.vel)" not in blocked
    assert len(blocked) == 2 + 2 + 2 + 9
