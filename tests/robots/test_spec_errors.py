"""Robot YAMLs with wrong fields are rejected with a message naming the file and field."""

from __future__ import annotations

import pytest
import yaml

from tiangou.errors import RobotSpecError
from tiangou.paths import conf_dir
from tiangou.robots import load_robot


def _write(tmp_path, mutate):
    data = yaml.safe_load((conf_dir() / "robots" / "go1.yaml").read_text())
    mutate(data)
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_missing_joint_name(tmp_path):
    path = _write(tmp_path, lambda d: d["legs"]["FR"].pop("joints"))
    with pytest.raises(RobotSpecError, match=r"robot\.yaml: legs\.FR\.joints: required key is missing"):
        load_robot(path)


def test_wrong_type(tmp_path):
    path = _write(tmp_path, lambda d: d["pd"].__setitem__("kp", "stiff"))
    with pytest.raises(RobotSpecError, match=r"pd\.kp: .*number"):
        load_robot(path)


def test_unknown_key(tmp_path):
    path = _write(tmp_path, lambda d: d.__setitem__("colour", "red"))
    with pytest.raises(RobotSpecError, match="colour: unknown key"):
        load_robot(path)


def test_joint_not_in_urdf(tmp_path):
    from tiangou.robots import load_robot as load

    urdf = load("go1").urdf_path

    def mutate(d):
        d.pop("build")
        d["urdf"] = str(urdf)
        d["legs"]["RL"]["joints"][1] = "RL_thigh_jiont"

    path = _write(tmp_path, mutate)
    with pytest.raises(RobotSpecError, match=r"legs\.RL\.joints: thigh joint 'RL_thigh_jiont' not in"):
        load_robot(path)


def test_unknown_robot():
    with pytest.raises(RobotSpecError, match="unknown robot 'go2'"):
        load_robot("go2")


def test_leg_set_checked(tmp_path):
    path = _write(tmp_path, lambda d: d["legs"].pop("RL"))
    with pytest.raises(RobotSpecError, match="legs: .*expected legs"):
        load_robot(path)
