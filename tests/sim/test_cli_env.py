"""``tiangou env``: the quick look at the environment from the command line."""

from __future__ import annotations

import os
import subprocess
import sys


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "flows.cli", *args], capture_output=True, text=True,
                          env=os.environ.copy(), timeout=120)


def test_env_command_rolls_out_a_payload_variant_from_a_clip_file(tmp_path, trot):
    path = trot.save(tmp_path / "trot.parquet")
    out = _cli("env", "--clip", str(path), "--variant", "payload", "--steps", "30", "--set", "env.payload_kg=30")
    assert out.returncode == 0, out.stderr
    assert "payload: 1 clip(s), policy obs 77" in out.stdout and "kernel root_pose" in out.stdout
    base_mass = float(out.stdout.split("base mass ")[1].split(" kg")[0])
    assert 70 < base_mass < 73  # the 41.8 kg trunk plus 30 kg


def test_env_command_reports_a_bad_value_without_a_traceback():
    out = _cli("env", "--steps", "5", "--set", "env.control_dt=0.0031")
    assert out.returncode == 2 and "control_dt" in (out.stdout + out.stderr) and "Traceback" not in out.stderr
