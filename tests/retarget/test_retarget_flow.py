"""The ablation flow (cached cells, nested runs, table and figures) and the two CLI commands."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tiangou.motion.clip import MotionClip
from tiangou.retarget.reference_gait import reference_gait


@pytest.fixture(scope="module")
def source_file(tmp_path_factory, go1):
    """A Go1 clip with two labelled gaits, as the MPC source would give."""
    a = reference_gait(go1, "Trot", seconds=0.6, rate=50.0, vx=0.4, stance_drift=(0.05, 0.0))
    b = reference_gait(go1, "Turn Left", seconds=0.6, rate=50.0, vx=0.2, yaw_rate=0.9)
    n = len(a)
    clip = MotionClip(np.concatenate([a.t, b.t + a.t[-1] + 0.02]), np.concatenate([a.root_pos, b.root_pos]),
                      np.concatenate([a.root_quat, b.root_quat]), np.concatenate([a.q, b.q]),
                      np.concatenate([a.foot_pos, b.foot_pos]), np.concatenate([a.contacts, b.contacts]),
                      np.concatenate([a.gait, b.gait]), "go1")
    assert clip.gaits == ["Trot", "Turn Left"] and len(clip) == 2 * n
    return clip.save(tmp_path_factory.mktemp("src") / "go1.parquet")


def test_ablation_flow_table_figures_and_cache(source_file, tmp_path, monkeypatch):
    from mlflow import MlflowClient

    from flows.ablation import ablation_flow

    over = [f"retarget.ablation.source={source_file}"]
    res = ablation_flow(None, over, ["Trot", "Turn Left"], ["ik", "car", "car-cc"], str(tmp_path / "out"))
    table = pd.read_csv(res["report"]["table"])
    assert len(table) == 6 and set(table["variant"]) == {"ik", "car", "car-cc"}
    assert (table["checks_passed"]).all()
    ik = table[table.variant == "ik"]
    assert np.allclose(ik["ee_pos_l2_vs_ik_pct"], 0.0)
    trot = table[table.gait == "Trot"].set_index("variant")
    cc, car = trot.loc["car-cc", "foot_slip"], trot.loc["car", "foot_slip"]
    assert trot.loc["car-cc", "foot_slip_vs_car_pct"] == pytest.approx(100 * (cc - car) / car, rel=1e-4)
    assert pd.read_parquet(res["report"]["parquet"]).shape == table.shape
    assert len(res["report"]["figures"]) == 4
    client = MlflowClient()
    parent = client.get_run(res["parent_run_id"])
    exp = [parent.info.experiment_id]
    # flow run -> stage run -> cell runs
    stages = client.search_runs(exp, f"tags.mlflow.parentRunId = '{res['parent_run_id']}'")
    assert [r.info.run_id for r in stages] == [res["stage_run_id"]]
    assert stages[0].data.tags["stage"] == "retarget" and stages[0].info.status == "FINISHED"
    children = client.search_runs(exp, f"tags.mlflow.parentRunId = '{res['stage_run_id']}'")
    assert {r.data.tags["variant"] for r in children} == {"ik", "car", "car-cc"} and len(children) == 6
    # the summary table is the parent run's description, the cells' table the stage run's
    note = parent.data.tags["mlflow.note.content"]
    assert "### Ablation summary" in note and "| variant |" in note
    assert all(f"| {v} |" in note for v in ("ik", "car", "car-cc"))
    cells = stages[0].data.tags["mlflow.note.content"]
    assert "### Cells (6)" in cells and "| Turn Left | car-cc |" in cells
    arts = {a.path for a in client.list_artifacts(res["parent_run_id"])}
    assert {"ablation", "figures"} <= arts
    again = ablation_flow(None, over, ["Trot"], ["car"], str(tmp_path / "out2"))
    first = next(r for r in res["rows"] if r["gait"] == "Trot" and r["variant"] == "car")
    assert again["rows"][0]["mlflow_run_id"] == first["mlflow_run_id"]  # the cell came from the cache
    # the same cells again: the report's files are copied from the first build, the figures not redrawn
    import tasks.retarget

    drawn: list = []
    real = tasks.retarget.ablation_figures
    monkeypatch.setattr(tasks.retarget, "ablation_figures", lambda *a, **k: drawn.append(a) or real(*a, **k))
    third = ablation_flow(None, over, ["Trot", "Turn Left"], ["ik", "car", "car-cc"], str(tmp_path / "out3"))
    assert drawn == []
    for one, two in zip(res["report"]["figures"], third["report"]["figures"], strict=True):
        assert Path(one).read_bytes() == Path(two).read_bytes() and Path(two).parent == tmp_path / "out3" / "figures"
    assert Path(third["report"]["table"]).read_text() == Path(res["report"]["table"]).read_text()
    ablation_flow(None, over, ["Trot"], ["ik", "car"], str(tmp_path / "out4"))  # other cells: drawn afresh
    assert len(drawn) == 1


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "flows.cli", *args], capture_output=True, text=True,
                          env=os.environ.copy(), timeout=300)


def test_cli_retarget_writes_a_tiangou_clip(source_file, tmp_path):
    out = tmp_path / "tiangou.parquet"
    res = _cli("retarget", str(source_file), "--variant", "car", "--gait", "Trot", "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert "all physical checks pass" in res.stdout
    clip = MotionClip.load(out)
    assert clip.robot == "tiangou" and clip.meta["variant"] == "car" and set(clip.gaits) == {"Trot"}


def test_cli_bad_variant_exits_cleanly(source_file, tmp_path):
    res = _cli("retarget", str(source_file), "--variant", "car-zz", "--out", str(tmp_path / "x.parquet"))
    assert res.returncode == 2 and "unknown variant" in res.stderr and "Traceback" not in res.stderr


def test_ablation_over_readings_and_rates_writes_the_reproduction_table(source_file, tmp_path):
    from mlflow import MlflowClient

    from flows.ablation import ablation_flow

    over = [f"retarget.ablation.source={source_file}"]
    res = ablation_flow(None, over, ["Trot"], ["ik", "car", "car-cc"], str(tmp_path / "out"),
                        readings=["platform", "paper_printed"], rates=[50.0, 25.0])
    table = pd.read_csv(res["report"]["table"])
    assert len(table) == 2 * 2 * 3
    assert list(dict.fromkeys(table["reading"])) == ["platform", "paper_printed"]
    assert set(table["rate_hz"]) == {50.0, 25.0}
    frames = table.groupby("rate_hz")["frames"].first()
    assert frames[25.0] < frames[50.0]  # resampled: half the frames
    # changes are taken within each (reading, rate): every IK row is its own reference
    assert np.allclose(table[table.variant == "ik"]["joint_vel_l2_vs_ik_pct"], 0.0)
    ik_err = table[(table.variant == "ik")].set_index(["reading", "rate_hz"])["paper_ee_pos_l2_mm"]
    assert ik_err[("platform", 50.0)] < 1e-3 < ik_err[("paper_printed", 50.0)]  # exact IK vs GenLoco's call
    repro = pd.read_csv(res["report"]["reproduction"])
    assert {"platform @ 50 Hz [%]", "paper_printed @ 25 Hz verdict", "status"} <= set(repro.columns)
    assert repro.set_index("claim").loc["car_vs_ik_joint_vel", "platform @ 50 Hz [%]"] == pytest.approx(
        table[(table.reading == "platform") & (table.rate_hz == 50.0) & (table.variant == "car")][
            "joint_vel_l2_vs_ik_pct"].mean(), rel=1e-3)
    assert Path(res["report"]["reproduction_md"]).read_text().startswith("| claim |")
    assert len(res["report"]["figures"]) == 4 * 4  # one set per (reading, rate)
    client = MlflowClient()
    arts = {a.path for a in client.list_artifacts(res["parent_run_id"], "ablation")}
    assert {"ablation/reproduction.csv", "ablation/reproduction.md"} <= arts
    assert "### Reproduction of §IV-A" in client.get_run(res["parent_run_id"]).data.tags["mlflow.note.content"]
    cells = client.search_runs([client.get_run(res["parent_run_id"]).info.experiment_id],
                               f"tags.mlflow.parentRunId = '{res['stage_run_id']}'")
    assert {(r.data.tags["reading"], r.data.tags["rate_hz"]) for r in cells} == {
        ("platform", "50.0"), ("platform", "25.0"), ("paper_printed", "50.0"), ("paper_printed", "25.0")}
    assert {r.data.params["ik.backend"] for r in cells} == {"exact", "genloco"}


def test_cli_ablation_bad_reading_or_rate_exits_cleanly(source_file):
    res = _cli("ablation", "--readings", "paper_typo", "--set", f"retarget.ablation.source={source_file}")
    assert res.returncode == 2 and "unknown reading 'paper_typo'" in res.stderr and "Traceback" not in res.stderr
    res = _cli("ablation", "--rates", "fast", "--set", f"retarget.ablation.source={source_file}")
    assert res.returncode == 2 and "--rates" in res.stderr and "Traceback" not in res.stderr
