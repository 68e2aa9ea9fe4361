"""tools/pick_checkpoint.py: the command line over :mod:`tiangou.evaluate.pick` (whose selection and rules are
tested in tests/evaluate/test_pick.py): bad input is a clear error and a non-zero exit, no table written."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _pick(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "tools" / "pick_checkpoint.py"), *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def test_a_run_without_checkpoints_or_with_a_missing_one_is_named(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    out = _pick(str(empty), "--clip", "x.parquet", "--out", str(tmp_path / "out"))
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert f"error: {empty}: no model_<iteration>.pt checkpoints" in out.stderr
    (empty / "model_0.pt").write_bytes(b"")
    out = _pick(str(empty), "--clip", "x.parquet", "--out", str(tmp_path / "out"), "--checkpoint", "40")
    assert out.returncode == 2 and "no checkpoint for iteration(s) [40]; found [0]" in out.stderr
    out = _pick(str(empty), "--clip", "x.parquet", "--out", str(tmp_path / "out"), "--rule", "switches")
    assert out.returncode == 2 and "error: --rule switches needs --switches N" in out.stderr
    assert "Traceback" not in out.stderr
    assert not (tmp_path / "out").exists()


def test_checkpoints_that_cannot_be_walked_are_rows_and_exit_non_zero(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    for i in (0, 20):
        (run / f"model_{i}.pt").write_bytes(b"not a checkpoint")
    out = _pick(str(run), "--clip", str(tmp_path / "missing.parquet"), "--out", str(tmp_path / "out"))
    assert out.returncode == 1 and "Traceback" not in out.stderr
    assert "error: no checkpoint could be walked: 0: " in out.stderr
    table = (tmp_path / "out" / "checkpoints.csv").read_text().splitlines()
    assert table[0].startswith("iteration,error") and len(table) == 3
    assert not (tmp_path / "out" / "best").exists()
