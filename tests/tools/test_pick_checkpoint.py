"""tools/pick_checkpoint.py: which checkpoints it walks, and the order it ranks them in (the walk itself is
``evaluate_bundle``, tested in tests/evaluate)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("pick_checkpoint", ROOT / "tools" / "pick_checkpoint.py")
pick = importlib.util.module_from_spec(spec)
spec.loader.exec_module(pick)


def _run(tmp_path: Path, its: list[int]) -> Path:
    for i in its:
        (tmp_path / f"model_{i}.pt").write_bytes(b"")
    (tmp_path / "model_best.pt").write_bytes(b"")  # not an iteration: ignored
    return tmp_path


def test_every_nth_from_a_start_and_always_the_last(tmp_path):
    run = _run(tmp_path, [0, 20, 40, 60, 80, 90])
    assert [i for i, _ in pick.checkpoints(run, 40, 20, [])] == [40, 80, 90]
    assert [i for i, _ in pick.checkpoints(run, 1, 0, [])] == [0, 20, 40, 60, 80, 90]
    assert [i for i, _ in pick.checkpoints(run, 1, 0, [60, 20])] == [60, 20]


def test_missing_checkpoints_are_named(tmp_path):
    run = _run(tmp_path, [0, 20])
    with pytest.raises(SystemExit, match=r"iteration\(s\) \[40\]; found \[0, 20\]"):
        pick.checkpoints(run, 1, 0, [40])
    with pytest.raises(SystemExit, match="no model_<iteration>.pt"):
        pick.checkpoints(tmp_path / "empty", 1, 0, [])


def test_champion_rule_puts_survival_first_and_tracked_rule_the_segments():
    falls_tracks = {"iteration": 1, "survival": 0.4, "tracking_error": 0.1, "tracked": 3}
    walks_stands = {"iteration": 2, "survival": 1.0, "tracking_error": 0.8, "tracked": 1}
    walks_better = {"iteration": 3, "survival": 1.0, "tracking_error": 0.5, "tracked": 1}
    broken = {"iteration": 4, "error": "RuntimeError: bad"}
    rows = [falls_tracks, walks_stands, walks_better, broken]
    assert max(rows, key=pick.rank_key("champion"))["iteration"] == 3
    assert max(rows, key=pick.rank_key("tracked"))["iteration"] == 1


def test_load_rule_puts_the_loaded_walk_first():
    carries = {"iteration": 1, "survival": 0.9, "tracking_error": 0.4, "tracked": 2, "load.survival": 1.0,
               "load.peak_mps": 0.3}
    carries_faster = {**carries, "iteration": 2, "load.peak_mps": 0.6}
    drops_it = {"iteration": 3, "survival": 1.0, "tracking_error": 0.1, "tracked": 4, "load.survival": 0.2,
                "load.peak_mps": 0.9}
    not_walked = {"iteration": 4, "survival": 1.0, "tracking_error": 0.1, "tracked": 4}  # mobility off
    rows = [carries, carries_faster, drops_it, not_walked]
    assert max(rows, key=pick.rank_key("load"))["iteration"] == 2
    assert max(rows, key=pick.rank_key("champion"))["iteration"] in (3, 4)


def test_a_row_carries_the_mobility_walks():
    import pandas as pd

    class Ev:
        key = {"survival": 1.0, "tracking_error": 0.2}
        tables = {"tracking": pd.DataFrame([{"robot": "tiangou", "segment": "forward", "tracked": True,
                                             "achieved": 0.8}]),
                  "mobility": pd.DataFrame([{"walk": "load", "survival": 0.5, "peak_mps": 0.61},
                                            {"walk": "turn", "survival": 1.0}])}

    row = pick.row_of(7, Ev())
    assert row["load.survival"] == 0.5 and row["load.peak_mps"] == 0.61 and row["turn.survival"] == 1.0
    assert "turn.peak_mps" not in row and row["forward"] == 0.8 and row["tracked"] == 1
