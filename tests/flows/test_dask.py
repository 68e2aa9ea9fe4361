"""A 2-worker Dask run completes its tasks on both workers, which log into the same MLflow store."""

from __future__ import annotations

import os

from tasks.tracking import client


def test_two_dask_workers_share_the_work():
    from flows.robots import robots_flow

    cards = robots_flow(None, ["robots.cards=[go1, tiangou]"], refresh=True, workers=2)
    pids = {c["computed_by"]["pid"] for c in cards}
    assert len(pids) == 2 and os.getpid() not in pids
    c = client()
    for card in cards:  # each worker logged into the flow's store, not its own default
        run = c.get_run(card["mlflow_run_id"])
        assert run.info.status == "FINISHED"
        assert run.data.tags["mlflow.runName"] == f"robot:{card['name']}"


def test_ablation_cells_on_two_dask_workers(tmp_path):
    from flows.ablation import run_ablation
    from tiangou.paths import PROJECT_ROOT

    sample = PROJECT_ROOT / "data" / "sample_go1_log.parquet"
    result = run_ablation("quick", [f"retarget.ablation.source={sample}"], ["Trot", "Pace"], ["ik", "car"],
                          str(tmp_path / "ablation"), workers=2)
    assert sorted((r["gait"], r["variant"]) for r in result["rows"]) == [("Pace", "car"), ("Pace", "ik"),
                                                                          ("Trot", "car"), ("Trot", "ik")]
    c = client()
    assert c.get_run(result["stage_run_id"]).data.tags["mlflow.parentRunId"] == result["parent_run_id"]
    for row in result["rows"]:  # cells nest under the retarget stage's run
        assert c.get_run(row["mlflow_run_id"]).data.tags["mlflow.parentRunId"] == result["stage_run_id"]
    assert (tmp_path / "ablation" / "ablation.csv").exists()
