"""Stage caching across the source and retarget stages, `tiangou stage`, and the CAR sweep."""

from __future__ import annotations

import pandas as pd
import pytest

from tests.flows.conftest import TINY_TRANSFER
from tiangou.paths import PROJECT_ROOT

SAMPLE = str(PROJECT_ROOT / "data" / "sample_go1_log.parquet")
SMALL = [*TINY_TRANSFER, "retarget.ablation.variants=[ik, car]"]


def _stages(result):
    return {r["stage"]: r for r in result["stages"]}


def test_retarget_change_reruns_retarget_not_source():
    from flows.transfer import transfer_flow

    first = _stages(transfer_flow("quick", SMALL, until="ablation"))
    assert "EE vs Eq. 3" in first["retarget"]["metrics"]["Trot"]
    again = _stages(transfer_flow("quick", SMALL, until="ablation"))
    assert all(r["cached"] for r in again.values())
    changed = _stages(transfer_flow("quick", [*SMALL, "retarget.eta=0.2"], until="ablation"))
    assert changed["source"]["cached"] and changed["robots"]["cached"]
    assert not changed["retarget"]["cached"] and not changed["ablation"]["cached"]
    # --refresh retarget: retarget reruns; its output is identical, so the ablation cells stay cached
    refreshed = _stages(transfer_flow("quick", SMALL, refresh=["retarget"], until="ablation"))
    assert not refreshed["retarget"]["cached"] and refreshed["source"]["cached"]
    assert refreshed["ablation"]["cached"]


def test_transfer_ablation_runs_readings_and_rates():
    from mlflow import MlflowClient

    from flows.transfer import transfer_flow

    over = [*SMALL, "retarget.ablation.readings=[platform, paper_printed]", "retarget.ablation.rates=[25]"]
    result = transfer_flow("quick", over, until="ablation")
    assert _stages(result)["ablation"]["metrics"]["cells"] == 2 * 1 * 1 * 2  # readings x rates x gaits x variants
    client = MlflowClient()
    exp = client.get_run(result["parent_run_id"]).info.experiment_id
    cells = client.search_runs([exp], "tags.reading = 'paper_printed' and tags.stage = 'retarget'")
    assert {r.data.tags["variant"] for r in cells} >= {"ik", "car"}
    assert {r.data.tags["rate_hz"] for r in cells} == {"25.0"} and {r.data.params["ik.backend"] for r in cells} == {"genloco"}
    stage = client.search_runs([exp], f"tags.mlflow.parentRunId = '{result['parent_run_id']}' and tags.stage = 'ablation'")
    assert stage and {"ablation/reproduction.csv", "ablation/reproduction.md"} <= {
        a.path for a in client.list_artifacts(stage[0].info.run_id, "ablation")}


def test_stage_alone_needs_cached_upstream():
    from flows.transfer import transfer_flow
    from tiangou.errors import ConfigError

    alone = _stages(transfer_flow("quick", SMALL, refresh=["retarget"], only="retarget"))
    assert list(alone) == ["robots", "source", "retarget"]
    assert alone["source"]["cached"] and not alone["retarget"]["cached"]
    with pytest.raises(ConfigError, match="stage 'source' has no cached result"):
        transfer_flow("quick", [*SMALL, "retarget.ablation.variants=[car]", "gaits.seconds=1.25"], only="retarget")


def test_sweep_table_compares_against_baseline():
    from flows.sweep import sweep_flow
    from tiangou.config import load_config
    from tiangou.sweep import METRICS

    cfg = load_config("quick")
    configured = {k: getattr(cfg.retarget, k) for k in cfg.section("sweep").grids}
    assert "eta" in configured and configured["eta"] != 0.3
    # an override merges into conf/sweep.yaml's grids (it cannot drop one): every parameter gets its
    # configured value -- the baseline's configuration again, cached -- and eta one other value
    grids = [f"sweep.grids.{k}=[{v}]" for k, v in configured.items() if k != "eta"]
    result = sweep_flow("quick", [f"retarget.ablation.source={SAMPLE}", "sweep.gaits=[Trot]", *grids,
                                  f"sweep.grids.eta=[0.3, {configured['eta']}]"])
    df = pd.read_csv(result["table"])
    assert result["rows"] == len(df) == len(configured) + 2
    assert set(df["parameter"]) == {"baseline", *configured}
    base = df[df["parameter"] == "baseline"].iloc[0]
    changed = df[(df["parameter"] == "eta") & (df["value"] == 0.3)].iloc[0]
    # a different configuration retargets differently; its change [%] is measured against the baseline
    assert changed["joint_vel_l2"] != pytest.approx(base["joint_vel_l2"], rel=1e-4)
    assert changed["joint_vel_l2_vs_baseline_pct"] != pytest.approx(0.0, abs=1e-3)
    for m in METRICS:
        if base[m] != 0:
            expected = 100.0 * (changed[m] - base[m]) / base[m]
            assert changed[f"{m}_vs_baseline_pct"] == pytest.approx(expected, rel=1e-4, abs=1e-4), m
    # the baseline's configuration reached through any parameter's grid gives the baseline's numbers
    same = df[(df["parameter"] != "baseline") & ~((df["parameter"] == "eta") & (df["value"] == 0.3))]
    assert len(same) == len(configured)
    for _, row in same.iterrows():
        assert row["value"] == pytest.approx(configured[row["parameter"]])
        for m in METRICS:
            assert row[m] == pytest.approx(base[m], rel=1e-9), (row["parameter"], m)
            if base[m] != 0:
                assert row[f"{m}_vs_baseline_pct"] == pytest.approx(0.0, abs=1e-9), (row["parameter"], m)


def test_sweep_rejects_unknown_parameter():
    from tiangou.config import load_config
    from tiangou.errors import ConfigError

    with pytest.raises(ConfigError, match="sweep.grids: .*kp: not a sweepable"):
        load_config(None, ["sweep.grids.kp=[1]"]).section("sweep")


def test_retarget_stage_films_each_training_gait_once():
    """The retarget stage's cell logs Go1 beside Tiangou (videos/); a rerun is cached, a new frame rate films again."""
    from flows.transfer import transfer_flow
    from tasks.tracking import client
    from tiangou.render.video import probe_video

    over = [*SMALL, "transfer.retarget_video.fps=5", "transfer.retarget_video.width=96",
            "transfer.retarget_video.height=64"]
    first = transfer_flow("quick", over, until="retarget")
    c = client()
    exp = c.get_run(first["parent_run_id"]).info.experiment_id
    cells = [r for r in c.search_runs([exp], "tags.stage = 'retarget' and tags.gait = 'Trot'")
             if r.data.tags.get("variant")]
    assert cells, "no retarget cell run"
    arts = {a.path for a in c.list_artifacts(cells[0].info.run_id, "videos")}
    variant = cells[0].data.tags["variant"]
    assert {f"videos/Trot_{variant}.webm", f"videos/Trot_{variant}.png"} <= arts, arts
    local = c.download_artifacts(cells[0].info.run_id, f"videos/Trot_{variant}.webm")
    got = probe_video(local)
    assert (got.width, got.height) == (2 * 96, 64) and got.frames >= 5  # Go1 and Tiangou side by side
    again = _stages(transfer_flow("quick", over, until="retarget"))
    assert again["retarget"]["cached"]
    faster = _stages(transfer_flow("quick", [*over, "transfer.retarget_video.fps=4"], until="retarget"))
    assert not faster["retarget"]["cached"] and faster["source"]["cached"]
