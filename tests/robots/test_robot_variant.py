"""A robot variant (``extends:``): the base robot with some fields in place, its errors named by file."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from tiangou.errors import RobotSpecError
from tiangou.paths import conf_dir
from tiangou.robots.spec import load_robot


def test_the_geared_knee_reading_is_tiangou_with_a_stronger_calf():
    base, geared = load_robot("tiangou"), load_robot("tiangou_calf15")
    assert geared.name == base.name == "tiangou"  # the same robot: its clips and bundles name it so
    assert list(geared.model.transmission) == [1.0, 1.0, 1.5]
    np.testing.assert_allclose(geared.servo_torque_limits, base.servo_torque_limits)
    np.testing.assert_allclose(geared.torque_limits, np.tile([57.5, 57.5, 86.25], 4))
    # the safety window follows the peak joint torque, so the two readings' bundles differ in their limits
    assert geared.safety.torque_limit == pytest.approx(86.25) and base.safety.torque_limit == pytest.approx(57.5)
    assert geared.safety.differences(base.safety)
    # everything else is the base's
    np.testing.assert_allclose(geared.default_q, base.default_q)
    assert geared.model.build == base.model.build and geared.joint_names == base.joint_names


def test_a_variant_of_a_urdf_robot_keeps_the_base_urdf_and_merges_mappings(tmp_path):
    a1 = load_robot("a1")
    (tmp_path / "v.yaml").write_text(yaml.safe_dump(
        {"extends": str(conf_dir() / "robots" / "a1.yaml"), "pd": {"kp": 123.0}}))
    v = load_robot(tmp_path / "v.yaml")
    assert v.urdf_path == a1.urdf_path and v.model.pd.kp == 123.0 and v.model.pd.kd == a1.model.pd.kd


def test_variant_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("extends: no_such_robot_xyz\n")
    with pytest.raises(RobotSpecError, match="unknown robot 'no_such_robot_xyz'"):
        load_robot(bad)
    bad.write_text("extends: [tiangou]\n")
    with pytest.raises(RobotSpecError, match=r"bad\.yaml: extends: expected a robot name or a YAML path"):
        load_robot(bad)
    bad.write_text("extends: missing.yaml\n")
    with pytest.raises(RobotSpecError, match=r"bad\.yaml: extends: file .*missing\.yaml does not exist"):
        load_robot(bad)
    (tmp_path / "a.yaml").write_text("extends: b.yaml\n")
    (tmp_path / "b.yaml").write_text("extends: a.yaml\n")
    with pytest.raises(RobotSpecError, match=r"extends: a cycle \(a\.yaml -> b\.yaml -> a\.yaml\)"):
        load_robot(tmp_path / "a.yaml")
    bad.write_text("extends: tiangou\ntransmission: [1.0, 1.0, -2.0]\n")
    with pytest.raises(RobotSpecError, match=r"bad\.yaml.*transmission"):
        load_robot(bad)
