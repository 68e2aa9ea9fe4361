"""The CLI explains itself and turns bad input into a clear message with a non-zero exit."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "flows.cli", *args], capture_output=True, text=True, env=os.environ.copy(),
                          timeout=300)


@pytest.mark.parametrize("args", [["--help"], ["robots", "--help"]])
def test_help(args):
    out = _cli(*args)
    assert out.returncode == 0, out.stderr
    assert "Usage" in out.stdout
    if args[0] == "robots":
        assert "--set" in out.stdout and "--preset" in out.stdout and "model card" in out.stdout


def test_bad_override_exits_cleanly():
    out = _cli("robots", "--no-log", "--set", "run.sed=3")
    assert out.returncode == 2
    assert "run.sed: unknown key" in out.stderr
    assert "Traceback" not in out.stderr + out.stdout


def test_robots_card_without_logging(tmp_path):
    out = _cli("robots", "--no-log", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert "tiangou" in out.stdout and "80.0" in out.stdout and "1.8333" in out.stdout
    assert (tmp_path / "tiangou.urdf").exists() and (tmp_path / "go1.urdf").exists()
