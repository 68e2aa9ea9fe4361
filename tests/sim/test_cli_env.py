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
    assert "payload on pybullet: 1 clip(s), policy obs 77" in out.stdout and "kernel root_pose" in out.stdout
    base_mass = float(out.stdout.split("base mass ")[1].split(" kg")[0])
    assert 70 < base_mass < 73  # the 41.8 kg trunk plus 30 kg


def test_env_command_reports_a_bad_value_without_a_traceback():
    out = _cli("env", "--steps", "5", "--set", "env.control_dt=0.0031")
    assert out.returncode == 2 and "control_dt" in (out.stdout + out.stderr) and "Traceback" not in out.stderr


def test_env_command_on_mujoco_and_a_gpu_backend_without_a_gpu(trot, tmp_path):
    path = trot.save(tmp_path / "trot.parquet")
    out = _cli("env", "--clip", str(path), "--steps", "30", "--set", "env.backend=mujoco")
    assert out.returncode == 0, out.stderr
    assert "single on mujoco: 1 clip(s)" in out.stdout and "mean reward per step" in out.stdout
    try:
        import warp as wp

        wp.config.quiet = True
        if wp.is_cuda_available():
            return  # a GPU machine runs mujoco_warp for real (tests/sim/test_backends.py)
    except ImportError:
        pass
    out = _cli("env", "--steps", "5", "--set", "env.backend=mujoco_warp")
    assert out.returncode == 2 and "mujoco_warp" in (out.stdout + out.stderr) and "Traceback" not in out.stderr
