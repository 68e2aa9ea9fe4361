"""The source checked too: its own stance-foot height by its FK, flagged with the YAML fields that could explain it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import yaml

from tiangou.motion.motion_imitation import read_motion_imitation, write_motion_imitation
from tiangou.motion.source_check import source_stance_check
from tiangou.paths import conf_dir
from tiangou.retarget.reference_gait import reference_gait
from tiangou.robots import load_robot


def _yaml_with(tmp_path: Path, **fields) -> Path:
    data = yaml.safe_load((conf_dir() / "robots" / "go1.yaml").read_text())
    data["urdf"] = str((conf_dir() / "robots" / data["urdf"]).resolve()) if "urdf" in data else None
    if data["urdf"] is None:
        data.pop("urdf")
    data.update(fields)
    path = tmp_path / "go1_log.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_grounded_source_passes_and_a_floating_one_is_explained(go1, tmp_path):
    clip = reference_gait(go1, "Trot", seconds=1.0, rate=50.0, vx=0.3)
    ok = source_stance_check(clip, go1)
    assert ok["source_feet_on_ground"] and ok["state"] == "ok" and abs(ok["worst_m"]) < 0.005
    assert "explain" not in ok
    # the same motion read as a log whose knees are offset by -0.3 rad (bent further): the feet float in its own FK
    json_path = write_motion_imitation(clip, tmp_path / "trot.json")
    offset = load_robot(_yaml_with(tmp_path, joint_offsets=[0.0, 0.0, -0.3]))
    shifted = read_motion_imitation(json_path, robot=str(offset.source))
    bad = source_stance_check(shifted, offset)
    assert not bad["source_feet_on_ground"] and bad["state"] == "floating" and bad["worst_m"] > 0.03
    fields = " ".join(bad["explain"])
    for name in ("joint_offsets", "joint_directions", "foot_radius", "base_rotation"):
        assert name in fields
    # declaring the inverse offset restores it: the option explains the float
    fixed = load_robot(_yaml_with(tmp_path, joint_offsets=[0.0, 0.0, 0.0]))
    assert source_stance_check(read_motion_imitation(json_path, robot=str(fixed.source)), fixed)["state"] == "ok"


def test_joint_directions_are_validated(tmp_path):
    import pytest

    from tiangou.errors import RobotSpecError

    with pytest.raises(RobotSpecError, match="joint_directions"):
        load_robot(_yaml_with(tmp_path, joint_directions=[1, 0.5, 1]))


def test_ingest_cli_prints_the_source_check(go1, tmp_path):
    clip = reference_gait(go1, "Trot", seconds=1.0, rate=50.0, vx=0.3)
    path = write_motion_imitation(clip, tmp_path / "trot.json")
    res = subprocess.run([sys.executable, "-m", "flows.cli", "ingest", str(path)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert "source stance-foot height" in res.stdout and "on the ground" in res.stdout
