"""Batched numpy FK matches PyBullet within 1 mm on random poses."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from tiangou.robots import MARKER_NAMES, Kinematics, load_robot
from tiangou.robots.pybullet_model import BulletRobot, new_client
from tiangou.transforms import matrix_to_quat, quat_to_matrix


@pytest.mark.parametrize("name", ["go1", "tiangou"])
def test_fk_matches_pybullet(name):
    spec = load_robot(name)
    kin = Kinematics(spec)
    rng = np.random.default_rng(0)
    n = 25
    q = rng.uniform(spec.q_lower, spec.q_upper, size=(n, 12))
    pos = rng.normal(size=(n, 3))
    quat = rng.normal(size=(n, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    ours = kin.foot_positions(q, pos, quat)
    markers = kin.markers(q, pos, quat)
    client = new_client(plane=False)
    try:
        robot = BulletRobot(spec, client)
        for i in range(n):
            robot.reset(q[i], pos[i], quat[i])
            theirs = robot.foot_positions()
            assert np.abs(ours[i] - theirs).max() < 1e-3
            np.testing.assert_allclose(markers[i, 3:16:4], theirs, atol=1e-3)  # toes
            for leg, jname in enumerate(spec.joint_names[::3]):  # hips = abduction joint frames
                state = pb.getLinkState(robot.id, robot.joint_index[jname], computeForwardKinematics=True,
                                        physicsClientId=client)
                np.testing.assert_allclose(markers[i, 4 * leg], state[4], atol=1e-3)
    finally:
        pb.disconnect(client)
    assert markers.shape == (n, 19, 3) and len(MARKER_NAMES) == 19


def test_body_markers_follow_the_base(go1):
    kin = Kinematics(go1)
    yaw = np.pi / 2
    quat = np.array([0, 0, np.sin(yaw / 2), np.cos(yaw / 2)])
    m = kin.markers(go1.default_q, np.array([1.0, 2.0, 0.3]), quat)[0]
    np.testing.assert_allclose(m[16], [1.0, 2.0, 0.3])  # centre
    np.testing.assert_allclose(m[17], [1.0, 2.0 + 0.1881, 0.3], atol=1e-12)  # head ahead along +y


def test_quaternion_round_trip():
    rng = np.random.default_rng(1)
    q = rng.normal(size=(10, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 3] < 0] *= -1
    np.testing.assert_allclose(matrix_to_quat(quat_to_matrix(q)), q, atol=1e-10)
