"""Quaternion identities (property tests) and cross-checks against scipy's Rotation."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from creature_puppet.core import quat

finite = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
quats = arrays(float, (4,), elements=finite).filter(lambda q: np.linalg.norm(q) > 0.1).map(quat.normalize)
vecs = arrays(float, (3,), elements=st.floats(-10, 10, allow_nan=False))


def same_rotation(a, b, atol=1e-9):
    return np.allclose(np.abs(np.sum(a * b, axis=-1)), 1.0, atol=atol)


def to_scipy(q):
    return Rotation.from_quat(np.asarray(q)[..., [1, 2, 3, 0]])


@settings(max_examples=200, deadline=None)
@given(quats, quats, vecs)
def test_mul_composes_rotations(a, b, v):
    assert np.allclose(quat.rotate(quat.mul(a, b), v), quat.rotate(a, quat.rotate(b, v)), atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(quats, vecs)
def test_inverse_undoes_rotation_and_preserves_length(q, v):
    r = quat.rotate(q, v)
    assert np.isclose(np.linalg.norm(r), np.linalg.norm(v))
    assert np.allclose(quat.rotate(quat.inv(q), r), v, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(quats)
def test_log_exp_and_matrix_round_trips(q):
    assert same_rotation(quat.from_rotvec(quat.to_rotvec(q)), q)
    assert same_rotation(quat.from_matrix(quat.to_matrix(q)), q)
    assert np.linalg.norm(quat.to_rotvec(q)) <= np.pi + 1e-9


@pytest.mark.parametrize("order", ["zyx", "xyz", "zxy", "yxz", "yzx", "xzy"])
def test_euler_matches_scipy_intrinsic_and_inverts(order):
    rng = np.random.default_rng(1)
    a = rng.uniform(-np.pi, np.pi, (500, 3))
    a[:, 1] = rng.uniform(-1.5, 1.5, 500)
    q = quat.from_euler(a, order)
    assert same_rotation(q, Rotation.from_euler(order.upper(), a).as_quat()[:, [3, 0, 1, 2]])
    assert np.allclose(quat.angle_between(quat.from_euler(quat.to_euler(q, order), order), q), 0.0, atol=1e-7)


@pytest.mark.parametrize("order", ["zyx", "xyz", "yxz"])
def test_euler_at_gimbal_lock_still_reproduces_rotation(order):
    a = np.array([[0.3, np.pi / 2, 0.2], [-1.0, -np.pi / 2, 0.7]])
    q = quat.from_euler(a, order)
    assert np.allclose(quat.angle_between(quat.from_euler(quat.to_euler(q, order), order), q), 0.0, atol=1e-6)


def test_matrix_and_rotation_match_scipy_on_a_batch():
    rng = np.random.default_rng(2)
    q = quat.normalize(rng.normal(size=(300, 4)))
    v = rng.normal(size=(300, 3))
    assert np.allclose(quat.to_matrix(q), to_scipy(q).as_matrix())
    assert np.allclose(quat.rotate(q, v), to_scipy(q).apply(v))
    assert np.allclose(quat.to_rotvec(q), to_scipy(q).as_rotvec())


def test_batched_equals_single():
    rng = np.random.default_rng(3)
    a = quat.normalize(rng.normal(size=(7, 5, 4)))
    b = quat.normalize(rng.normal(size=(7, 5, 4)))
    batched = quat.mul(a, b)
    single = np.array([[quat.mul(a[i, j], b[i, j]) for j in range(5)] for i in range(7)])
    assert np.allclose(batched, single)


def test_slerp_endpoints_midpoint_and_shortest_path():
    a = quat.from_axis_angle(np.array([0.0, 1.0, 0.0]), 0.0)
    b = quat.from_axis_angle(np.array([0.0, 1.0, 0.0]), 1.0)
    assert same_rotation(quat.slerp(a, b, 0.0), a)
    assert same_rotation(quat.slerp(a, b, 1.0), b)
    assert np.isclose(quat.angle(quat.slerp(a, b, 0.5)), 0.5)
    assert np.isclose(quat.angle(quat.slerp(a, -b, 0.5)), 0.5)  # -b is the same rotation


def test_unroll_removes_sign_flips():
    q = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), np.linspace(0, 3, 20))
    q[::3] *= -1
    u = quat.unroll(q)
    assert np.all(np.sum(u[1:] * u[:-1], axis=-1) > 0)
    assert same_rotation(u, q)


def test_between_and_yaw():
    rng = np.random.default_rng(4)
    u = rng.normal(size=(100, 3))
    v = rng.normal(size=(100, 3))
    q = quat.between(u, v)
    r = quat.rotate(q, u)
    assert np.allclose(r / np.linalg.norm(r, axis=-1, keepdims=True), v / np.linalg.norm(v, axis=-1, keepdims=True))
    opp = quat.between(np.array([1.0, 0, 0]), np.array([-1.0, 0, 0]))
    assert np.allclose(quat.rotate(opp, np.array([1.0, 0, 0])), [-1, 0, 0])
    theta = np.linspace(-3, 3, 13)
    assert np.allclose(quat.yaw(quat.from_yaw(theta)), theta)
