"""A URDF whose base link is not x-forward, z-up, declared with ``base_rotation``.

The Go1 model is wrapped in a new root link ``rot_base`` joined to ``trunk`` by a fixed joint of
rotation Rw (the joint's origin rpy): the trunk's world orientation is R_rot_base · Rw, so when the
trunk stands x-forward, z-up (identity) the URDF base link ``rot_base`` has orientation Rwᵀ, which
is what the wrapped YAML declares as ``base_rotation`` (motion_imitation's INIT_ROT).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pybullet as pb
import pytest
import yaml

from tiangou.errors import RobotSpecError
from tiangou.paths import conf_dir
from tiangou.robots import Kinematics, load_robot
from tiangou.robots.kinematics import body_leg_ratio, body_quat, leg_length, urdf_base_quat
from tiangou.robots.pybullet_model import BulletRobot, new_client
from tiangou.robots.urdf_model import parse_urdf
from tiangou.transforms import matrix_to_quat, quat_to_matrix, rpy_of, rpy_to_matrix

INIT_ROT_RPY = (np.pi / 2, 0.0, np.pi / 2)  # motion_imitation's laikago INIT_ROT (Euler → quaternion)

#: (joint origin rpy Rw of rot_base -> trunk, how base_rotation is written: "rpy", "quat" or the numbers)
CASES = {
    # base_rotation written as INIT_ROT = rpy(π/2, 0, π/2) = [[0,0,1],[1,0,0],[0,1,0]]; the joint is its
    # transpose [[0,1,0],[0,0,1],[1,0,0]], at pitch −π/2 (gimbal lock: roll 0, yaw −π/2), see
    # test_base_rotation_derivation
    "init_rot": ((0.0, -np.pi / 2, -np.pi / 2), list(INIT_ROT_RPY)),
    "joint_rpy_pi2_0_pi2": ((np.pi / 2, 0.0, np.pi / 2), "quat"),
    "generic": ((0.3, -0.7, 1.1), "rpy"),
}


def write_wrapped_go1(tmp_path, joint_rpy, form: str | list | None = "rpy", name: str = "go1_rot"):
    """Write ``<name>.urdf`` (Go1 under a rotated root link) and ``<name>.yaml`` into tmp_path.

    ``form``: how ``base_rotation`` (= Rwᵀ) is written, "rpy", "quat", the numbers themselves, or None
    to leave it out.
    Returns (yaml path, Rw).
    """
    go1 = load_robot("go1")
    rw = rpy_to_matrix(np.asarray(joint_rpy, dtype=float))
    root = ET.parse(go1.urdf_path).getroot()
    link = ET.Element("link", name="rot_base")
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
    ET.SubElement(inertial, "mass", value="0.001")
    ET.SubElement(inertial, "inertia", ixx="1e-7", ixy="0", ixz="0", iyy="1e-7", iyz="0", izz="1e-7")
    joint = ET.Element("joint", name="rot_base_to_trunk", type="fixed")
    ET.SubElement(joint, "parent", link="rot_base")
    ET.SubElement(joint, "child", link="trunk")
    ET.SubElement(joint, "origin", xyz="0 0 0", rpy=" ".join(repr(float(v)) for v in joint_rpy))
    root.insert(0, joint)
    root.insert(0, link)
    urdf = tmp_path / f"{name}.urdf"
    ET.ElementTree(root).write(urdf, xml_declaration=True, encoding="utf-8")

    data = yaml.safe_load((conf_dir() / "robots" / "go1.yaml").read_text())
    data.pop("build")
    data["name"] = name
    data["urdf"] = urdf.name  # relative to the YAML file
    data["base_link"] = "rot_base"
    rc = rw.T  # the URDF base orientation when the trunk is x-forward, z-up
    if form == "rpy":
        data["base_rotation"] = [float(v) for v in rpy_of(matrix_to_quat(rc))]
    elif form == "quat":
        data["base_rotation"] = [float(v) for v in matrix_to_quat(rc)]
    elif form is not None:
        data["base_rotation"] = [float(v) for v in form]
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path, rw


def _random_poses(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    go1 = load_robot("go1")
    q = rng.uniform(go1.q_lower, go1.q_upper, size=(n, 12))
    pos = rng.normal(size=(n, 3))
    quat = rng.normal(size=(n, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    return q, pos, quat


@pytest.mark.parametrize("case", sorted(CASES))
def test_base_rotation_derivation(tmp_path, case):
    joint_rpy, form = CASES[case]
    path, rw = write_wrapped_go1(tmp_path, joint_rpy, form)
    spec = load_robot(path)
    assert spec.has_base_rotation
    rc = spec.base_rotation
    np.testing.assert_allclose(rc, rw.T, atol=1e-12)
    np.testing.assert_allclose(rc @ rc.T, np.eye(3), atol=1e-12)
    # the trunk's world orientation with the URDF base at R_c: R_c · (fixed joint rotation) = I
    fixed = parse_urdf(spec.urdf_path).joints["rot_base_to_trunk"].rot
    np.testing.assert_allclose(rc @ fixed, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(quat_to_matrix(spec.base_quat_offset), rc, atol=1e-12)
    if case == "init_rot":
        np.testing.assert_allclose(spec.model.base_rotation, INIT_ROT_RPY, atol=1e-12)
        np.testing.assert_allclose(rc, [[0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-12)
        init_rot = np.array(pb.getQuaternionFromEuler(INIT_ROT_RPY))  # motion_imitation's INIT_ROT
        assert abs(abs(float(init_rot @ spec.base_quat_offset)) - 1.0) < 1e-12


@pytest.mark.parametrize("case", sorted(CASES))
def test_rotated_base_kinematics_match_go1(tmp_path, case):
    joint_rpy, form = CASES[case]
    go1, wrapped = load_robot("go1"), load_robot(write_wrapped_go1(tmp_path, joint_rpy, form)[0])
    plain, rot = Kinematics(go1), Kinematics(wrapped)
    q, pos, quat = _random_poses(20)
    # base-frame (body-frame) results
    np.testing.assert_allclose(rot.hip_positions, plain.hip_positions, atol=1e-9)
    np.testing.assert_allclose(rot.foot_positions(go1.default_q), plain.foot_positions(go1.default_q), atol=1e-9)
    np.testing.assert_allclose(rot.foot_positions(q), plain.foot_positions(q), atol=1e-9)
    np.testing.assert_allclose(rot.markers(q), plain.markers(q), atol=1e-9)
    np.testing.assert_allclose(rot.foot_jacobian(q), plain.foot_jacobian(q), atol=1e-6)
    assert abs(rot.standing_height() - plain.standing_height()) < 1e-9
    assert abs(body_leg_ratio(wrapped) - body_leg_ratio(go1)) < 1e-9
    assert abs(leg_length(wrapped) - leg_length(go1)) < 1e-9
    # world results with the URDF base pose converted from the body pose
    q_urdf = urdf_base_quat(wrapped, quat)
    np.testing.assert_allclose(body_quat(wrapped, q_urdf), quat, atol=1e-12)
    np.testing.assert_allclose(rot.markers(q, pos, q_urdf), plain.markers(q, pos, quat), atol=1e-9)
    np.testing.assert_allclose(rot.foot_positions(q, pos, q_urdf), plain.foot_positions(q, pos, quat), atol=1e-9)


def test_quat_helpers_batched_and_identity(tmp_path):
    go1 = load_robot("go1")
    wrapped = load_robot(write_wrapped_go1(tmp_path, CASES["generic"][0], "quat")[0])
    _, _, quat = _random_poses(6, seed=3)
    quat = quat.reshape(2, 3, 4)
    out = urdf_base_quat(wrapped, quat)
    assert out.shape == (2, 3, 4)
    np.testing.assert_allclose(quat_to_matrix(out), quat_to_matrix(quat) @ wrapped.base_rotation, atol=1e-12)
    np.testing.assert_allclose(quat_to_matrix(body_quat(wrapped, out)), quat_to_matrix(quat), atol=1e-12)
    one = urdf_base_quat(wrapped, quat[0, 0])  # a single (4,) quaternion
    np.testing.assert_allclose(one, out[0, 0], atol=1e-15)
    # a robot without base_rotation: identity mapping, bit for bit
    assert not go1.has_base_rotation
    np.testing.assert_array_equal(go1.base_rotation, np.eye(3))
    np.testing.assert_array_equal(go1.base_quat_offset, [0.0, 0.0, 0.0, 1.0])
    np.testing.assert_array_equal(urdf_base_quat(go1, quat), quat)
    np.testing.assert_array_equal(body_quat(go1, quat), quat)


def test_without_declared_rotation_results_differ(tmp_path):
    go1 = load_robot("go1")
    undeclared = load_robot(write_wrapped_go1(tmp_path, CASES["init_rot"][0], None)[0])
    assert not undeclared.has_base_rotation
    plain, rot = Kinematics(go1), Kinematics(undeclared)
    assert np.abs(rot.hip_positions - plain.hip_positions).max() > 0.05
    assert abs(rot.standing_height() - plain.standing_height()) > 0.05
    q, pos, quat = _random_poses(5)
    # even with the base pose converted as the true R_c would, the body markers are off
    declared = load_robot(write_wrapped_go1(tmp_path, CASES["init_rot"][0], "rpy", name="go1_rot_declared")[0])
    q_urdf = urdf_base_quat(declared, quat)
    assert np.abs(rot.markers(q, pos, q_urdf) - plain.markers(q, pos, quat)).max() > 0.05


def test_rotated_base_matches_pybullet(tmp_path):
    """PyBullet, loading the wrapped URDF at the converted base pose, puts trunk and feet where Go1's are."""
    wrapped = load_robot(write_wrapped_go1(tmp_path, CASES["generic"][0], "rpy")[0])
    go1 = load_robot("go1")
    q, pos, quat = _random_poses(5, seed=2)
    expected = Kinematics(go1).foot_positions(q, pos, quat)
    ours = Kinematics(wrapped).foot_positions(q, pos, urdf_base_quat(wrapped, quat))
    client = new_client(plane=False)
    try:
        robot = BulletRobot(wrapped, client)
        trunk = next(i for i in range(pb.getNumJoints(robot.id, physicsClientId=client))
                     if pb.getJointInfo(robot.id, i, physicsClientId=client)[12].decode() == "trunk")
        for i in range(len(q)):
            robot.reset(q[i], pos[i], urdf_base_quat(wrapped, quat[i]))
            state = pb.getLinkState(robot.id, trunk, computeForwardKinematics=True, physicsClientId=client)
            np.testing.assert_allclose(state[4], pos[i], atol=1e-6)
            np.testing.assert_allclose(quat_to_matrix(np.array(state[5])), quat_to_matrix(quat[i]), atol=1e-6)
            np.testing.assert_allclose(robot.foot_positions(), expected[i], atol=1e-3)
            np.testing.assert_allclose(ours[i], expected[i], atol=1e-9)
    finally:
        pb.disconnect(client)


@pytest.mark.parametrize("value, needle", [
    ([0.1, 0.2], r"base_rotation: .*expected 3 numbers .* or 4"),
    ([0.0, 0.0, 0.0, 0.0], r"base_rotation: .*must not be zero"),
    ([0.0, float("nan"), 0.0], r"base_rotation: .*finite"),
    ([0.0, 0.0, float("inf"), 1.0], r"base_rotation: .*finite"),
    ("sideways", r"base_rotation: "),
])
def test_bad_base_rotation_is_rejected(tmp_path, value, needle):
    data = yaml.safe_load((conf_dir() / "robots" / "go1.yaml").read_text())
    data["base_rotation"] = value
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(RobotSpecError, match=needle):
        load_robot(path)


def test_quaternion_base_rotation_is_normalised(tmp_path):
    data = yaml.safe_load((conf_dir() / "robots" / "go1.yaml").read_text())
    data["base_rotation"] = [0.0, 0.0, 2.0, 2.0]  # 90° yaw, not unit
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data))
    spec = load_robot(path)
    np.testing.assert_allclose(spec.model.base_rotation, [0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5)], atol=1e-15)
    np.testing.assert_allclose(spec.base_rotation, rpy_to_matrix(np.array([0.0, 0.0, np.pi / 2])), atol=1e-12)
