"""Robot YAMLs resolve their URDFs on any install: from any working directory, through packages."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from tiangou.errors import RobotSpecError
from tiangou.paths import conf_dir
from tiangou.robots.spec import load_robot

ROBOT_FILES = sorted((conf_dir() / "robots").glob("*.yaml"))


def test_there_are_robot_files():
    assert {p.stem for p in ROBOT_FILES} >= {"go1", "tiangou", "a1"}


@pytest.mark.parametrize("path", ROBOT_FILES, ids=lambda p: p.stem)
def test_every_robot_loads_from_outside_the_repository(path, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing may depend on the working directory
    spec = load_robot(path.stem)
    urdf = spec.urdf_path
    assert urdf.is_file() and urdf.stat().st_size > 0
    assert spec.q_lower.shape == (12,)
    # a spec naming a file inside the venv by a relative path would break on another install
    assert ".venv" not in (spec.model.urdf or "")


def test_package_path_resolves_through_the_package(tmp_path):
    import pybullet_data

    spec = load_robot("a1")
    assert spec.model.urdf.startswith("pybullet_data:")
    assert str(spec.urdf_path).startswith(str(Path(pybullet_data.getDataPath()).resolve()))


def _copy_with(tmp_path, urdf: str):
    data = yaml.safe_load((conf_dir() / "robots" / "a1.yaml").read_text())
    data["urdf"] = urdf
    out = tmp_path / "robot.yaml"
    out.write_text(yaml.safe_dump(data))
    return out


def test_unknown_package_is_named(tmp_path):
    path = _copy_with(tmp_path, "no_such_pkg_xyz:a1/a1.urdf")
    with pytest.raises(RobotSpecError, match=r"robot\.yaml: urdf: .*no_such_pkg_xyz.* not installed"):
        load_robot(path)


def test_missing_file_in_package_is_named(tmp_path):
    path = _copy_with(tmp_path, "pybullet_data:a1/nope.urdf")
    with pytest.raises(RobotSpecError, match=r"urdf: .*pybullet_data.* has no file 'a1/nope.urdf'"):
        load_robot(path)


def test_relative_path_still_relative_to_the_yaml(tmp_path):
    import shutil

    import pybullet_data

    src = Path(pybullet_data.getDataPath()) / "a1"
    shutil.copytree(src, tmp_path / "a1")
    path = _copy_with(tmp_path, "a1/a1.urdf")
    assert load_robot(path).urdf_path == (tmp_path / "a1" / "a1.urdf").resolve()
