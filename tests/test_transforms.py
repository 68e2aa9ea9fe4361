"""The hand-written rotations of tiangou.transforms against scipy.spatial.transform on random inputs."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from tiangou import transforms as T

N = 200


@pytest.fixture
def rng():
    return np.random.default_rng(20240607)


def _quats(rng, n=N):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _same_rotation(q1, q2, atol=1e-10):
    """Quaternions equal up to sign."""
    d = np.minimum(np.abs(q1 - q2).max(axis=-1), np.abs(q1 + q2).max(axis=-1))
    assert d.max() < atol


def test_quat_to_matrix(rng):
    q = _quats(rng)
    np.testing.assert_allclose(T.quat_to_matrix(q), Rotation.from_quat(q).as_matrix(), atol=1e-12)
    # not normalised: normalised first, as scipy does
    np.testing.assert_allclose(T.quat_to_matrix(3.0 * q), Rotation.from_quat(q).as_matrix(), atol=1e-12)
    # leading axes
    assert T.quat_to_matrix(q.reshape(10, 20, 4)).shape == (10, 20, 3, 3)


def test_matrix_to_quat(rng):
    q = _quats(rng)
    m = Rotation.from_quat(q).as_matrix()
    out = T.matrix_to_quat(m)
    _same_rotation(out, q)
    assert np.all(out[:, 3] >= 0)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-12)
    assert T.matrix_to_quat(m.reshape(4, 50, 3, 3)).shape == (4, 50, 4)
    assert T.matrix_to_quat(np.eye(3)).shape == (4,)


def test_rpy_to_matrix_and_back(rng):
    rpy = rng.uniform([-np.pi, -np.pi / 2 + 1e-3, -np.pi], [np.pi, np.pi / 2 - 1e-3, np.pi], size=(N, 3))
    expected = Rotation.from_euler("xyz", rpy).as_matrix()  # extrinsic x, y, z: R = Rz(yaw) Ry(pitch) Rx(roll)
    np.testing.assert_allclose(T.rpy_to_matrix(rpy), expected, atol=1e-12)
    q = Rotation.from_euler("xyz", rpy).as_quat()
    np.testing.assert_allclose(T.rpy_of(q), Rotation.from_quat(q).as_euler("xyz"), atol=1e-9)
    np.testing.assert_allclose(T.yaw_of(q), Rotation.from_quat(q).as_euler("xyz")[:, 2], atol=1e-9)


def test_axis_angle_matrix(rng):
    axis = rng.normal(size=3)
    angle = rng.uniform(-2 * np.pi, 2 * np.pi, size=N)
    unit = axis / np.linalg.norm(axis)
    expected = Rotation.from_rotvec(angle[:, None] * unit).as_matrix()
    np.testing.assert_allclose(T.axis_angle_matrix(axis, angle), expected, atol=1e-12)


def test_quat_multiply_and_conjugate(rng):
    a, b = _quats(rng), _quats(rng)
    expected = (Rotation.from_quat(a) * Rotation.from_quat(b)).as_quat()
    _same_rotation(T.quat_multiply(a, b), expected)
    _same_rotation(T.quat_conjugate(a), Rotation.from_quat(a).inv().as_quat())


def test_slerp(rng):
    q0, q1 = _quats(rng, 50), _quats(rng, 50)
    for t in (0.0, 0.2, 0.5, 0.9, 1.0):
        for a, b in zip(q0, q1, strict=True):
            # the shortest arc: scipy's Slerp between rotations (sign-free) is that arc too
            expected = Slerp([0.0, 1.0], Rotation.from_quat([a, b]))(t).as_quat()
            _same_rotation(T.slerp(a, b, t)[None], expected[None], atol=1e-9)
    # nearly equal quaternions: the linear fallback stays a unit quaternion on the same rotation
    a = q0[0]
    b = a + 1e-10
    _same_rotation(T.slerp(a, b / np.linalg.norm(b), 0.5)[None], a[None], atol=1e-8)


def test_to_heading(rng):
    xy = rng.normal(size=(N, 2))
    yaw = rng.uniform(-np.pi, np.pi, size=N)
    v = np.concatenate([xy, np.zeros((N, 1))], axis=1)
    expected = Rotation.from_euler("z", -yaw[:, None]).apply(v)[:, :2]
    np.testing.assert_allclose(T.to_heading(xy, yaw), expected, atol=1e-12)
    np.testing.assert_allclose(T.to_heading(T.to_heading(xy, yaw), -yaw), xy, atol=1e-12)


def test_quaternion_orders(rng):
    q = _quats(rng)
    np.testing.assert_array_equal(T.xyzw_to_wxyz(T.wxyz_to_xyzw(q)), q)
    np.testing.assert_array_equal(T.wxyz_to_xyzw(q)[:, 3], q[:, 0])
