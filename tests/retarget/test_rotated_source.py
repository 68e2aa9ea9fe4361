"""Retargeting from a source whose URDF base is not x-forward, z-up gives what the plain source gives.

The Go1 model is wrapped in a new root link ``rot_base`` joined to ``trunk`` by a fixed joint of
rotation Rw; the wrapped YAML declares ``base_rotation`` = Rwᵀ (the URDF base orientation when the
trunk stands x-forward, z-up). The same motion, with the clip's root orientation converted to the
URDF base link's (:func:`~tiangou.robots.kinematics.urdf_base_quat`), must retarget onto Tiangou
exactly as the plain Go1 clip does.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yaml

from tiangou.paths import conf_dir
from tiangou.retarget import RetargetConfig, retarget
from tiangou.retarget.foot_targets import LegMapping
from tiangou.retarget.reference_gait import reference_gait
from tiangou.robots import Kinematics, load_robot
from tiangou.robots.kinematics import body_quat, urdf_base_quat
from tiangou.transforms import matrix_to_quat, quat_to_matrix, rpy_to_matrix

#: fixed-joint rpy Rw (rot_base -> trunk): the transpose of motion_imitation's INIT_ROT rpy(π/2, 0, π/2),
#: and a generic rotation
JOINT_RPY = {"init_rot": (0.0, -np.pi / 2, -np.pi / 2), "generic": (0.3, -0.7, 1.1)}


def _wrapped_go1(tmp_path, joint_rpy, robot="go1"):
    """Go1 (or ``robot``) under a rotated root link: (spec, Rw); base_rotation = Rwᵀ written as a quaternion."""
    go1 = load_robot(robot)
    rw = rpy_to_matrix(np.asarray(joint_rpy, dtype=float))
    root = ET.parse(go1.urdf_path).getroot()
    joint = ET.Element("joint", name="rot_base_to_trunk", type="fixed")
    ET.SubElement(joint, "parent", link="rot_base")
    ET.SubElement(joint, "child", link=go1.model.base_link)
    ET.SubElement(joint, "origin", xyz="0 0 0", rpy=" ".join(repr(float(v)) for v in joint_rpy))
    root.insert(0, joint)
    root.insert(0, ET.Element("link", name="rot_base"))
    urdf = tmp_path / f"{robot}_rot.urdf"
    ET.ElementTree(root).write(urdf, xml_declaration=True, encoding="utf-8")
    data = yaml.safe_load((conf_dir() / "robots" / f"{robot}.yaml").read_text())
    data.pop("build")
    data.update(name=f"{robot}_rot", urdf=str(urdf), base_link="rot_base",
                base_rotation=[float(v) for v in matrix_to_quat(rw.T)])
    path = tmp_path / f"{robot}_rot.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_robot(path), rw


@pytest.fixture(scope="module")
def plain_run(go1, tiangou_spec):
    clip = reference_gait(go1, "Trot", seconds=0.5, rate=100.0, vx=0.4, yaw_rate=0.5)
    return clip, retarget(clip, go1, tiangou_spec, RetargetConfig(), "car")


@pytest.mark.parametrize("case", sorted(JOINT_RPY))
def test_rotated_source_retargets_like_plain_go1(tmp_path, go1, tiangou_spec, plain_run, case):
    wrapped, rw = _wrapped_go1(tmp_path, JOINT_RPY[case])
    np.testing.assert_allclose(wrapped.base_rotation, rw.T, atol=1e-12)
    if case == "init_rot":  # Rwᵀ is motion_imitation's laikago INIT_ROT, rpy(π/2, 0, π/2)
        np.testing.assert_allclose(wrapped.base_rotation, rpy_to_matrix(np.array([np.pi / 2, 0.0, np.pi / 2])),
                                   atol=1e-12)
    clip, plain = plain_run
    quat = urdf_base_quat(wrapped, clip.root_quat)
    # what a simulator of the wrapped URDF logs: the URDF base link's orientation, trunk as in the clip
    np.testing.assert_allclose(quat_to_matrix(quat), quat_to_matrix(clip.root_quat) @ rw.T, atol=1e-12)
    np.testing.assert_allclose(body_quat(wrapped, quat), clip.root_quat, atol=1e-12)
    src = dataclasses.replace(clip, root_quat=quat, robot=wrapped.name, meta=dict(clip.meta))

    # the source's geometry as retargeting sees it
    src_kin, go1_kin, tar_kin = Kinematics(wrapped), Kinematics(go1), Kinematics(tiangou_spec)
    assert abs(src_kin.standing_height() - go1_kin.standing_height()) < 1e-9
    ours, theirs = LegMapping.between(src_kin, tar_kin), LegMapping.between(go1_kin, tar_kin)
    np.testing.assert_allclose(ours.offset, theirs.offset, atol=1e-9)
    np.testing.assert_allclose(ours.target_hips, theirs.target_hips, atol=1e-12)
    assert abs(ours.height_offset - theirs.height_offset) < 1e-9

    rotated = retarget(src, wrapped, tiangou_spec, RetargetConfig(), "car")
    a, b = rotated.clip, plain.clip
    assert a.robot == b.robot == tiangou_spec.name
    np.testing.assert_allclose(a.root_pos, b.root_pos, atol=1e-6)
    np.testing.assert_allclose(np.abs(np.sum(a.root_quat * b.root_quat, axis=1)), 1.0, atol=1e-6)
    np.testing.assert_allclose(a.root_quat, b.root_quat, atol=1e-6)
    np.testing.assert_allclose(a.q, b.q, atol=1e-6)
    np.testing.assert_allclose(a.foot_pos, b.foot_pos, atol=1e-6)
    np.testing.assert_allclose(rotated.targets, plain.targets, atol=1e-6)


def test_undeclared_rotation_retargets_differently(tmp_path, go1, tiangou_spec, plain_run):
    """The same wrapped URDF without base_rotation: the source geometry is wrong (so the test above can fail)."""
    wrapped, _ = _wrapped_go1(tmp_path, JOINT_RPY["generic"])
    data = yaml.safe_load(wrapped.source.read_text())
    data.pop("base_rotation")
    path = tmp_path / "go1_rot_undeclared.yaml"
    path.write_text(yaml.safe_dump(data))
    undeclared = load_robot(path)
    ours = LegMapping.between(Kinematics(undeclared), Kinematics(tiangou_spec))
    theirs = LegMapping.between(Kinematics(go1), Kinematics(tiangou_spec))
    assert abs(ours.height_offset - theirs.height_offset) > 0.05 or np.abs(ours.offset - theirs.offset).max() > 0.05


def test_rotated_target_gets_the_same_motion(tmp_path, go1, tiangou_spec, plain_run):
    """Tiangou wrapped in a rotated base as the target: the same joints and feet; the clip keeps its URDF base's
    orientation (the IK is posed with it)."""
    wrapped, rw = _wrapped_go1(tmp_path, JOINT_RPY["generic"], robot="tiangou")
    clip, plain = plain_run
    rotated = retarget(clip, go1, wrapped, RetargetConfig(), "car")
    a, b = rotated.clip, plain.clip
    np.testing.assert_allclose(a.q, b.q, atol=1e-6)
    np.testing.assert_allclose(a.foot_pos, b.foot_pos, atol=1e-6)
    np.testing.assert_allclose(a.root_pos, b.root_pos, atol=1e-9)
    np.testing.assert_allclose(quat_to_matrix(a.root_quat), quat_to_matrix(b.root_quat) @ rw.T, atol=1e-9)


def test_a_user_robot_file_joins_the_cell_cache_key(tmp_path):
    """A robot given by YAML path is keyed by its contents: editing its base_rotation invalidates the cells."""
    from tasks.caching import task_key
    from tasks.retarget import retarget_cell, robot_files

    wrapped, _ = _wrapped_go1(tmp_path, JOINT_RPY["generic"])
    rc = RetargetConfig(source=str(wrapped.source)).model_dump(mode="json")
    files = robot_files(rc)
    assert files == [wrapped.source, wrapped.urdf_path]
    assert robot_files(RetargetConfig().model_dump(mode="json")) == []  # shipped robots: in every key already
    src = tmp_path / "clip.parquet"
    src.write_bytes(b"x")
    params = {"source_clip": src, "gait": "Trot", "variant": "car", "retarget_config": rc, "robots": files}
    before = task_key(retarget_cell, params)
    data = yaml.safe_load(wrapped.source.read_text())
    data["base_rotation"] = [0.0, 0.0, 0.1]
    wrapped.source.write_text(yaml.safe_dump(data))
    assert task_key(retarget_cell, params) != before
