"""The robots flow leaves a parent run with one child per robot in MLflow, with cards and URDFs."""

from __future__ import annotations

from tasks.tracking import PREFECT_FLOW_RUN_TAG, client


def test_robots_flow_logs_parent_and_children(tmp_path):
    from flows.robots import robots_flow

    cards = robots_flow(None, ["robots.cards=[go1, tiangou]"], refresh=True)
    assert [c["name"] for c in cards] == ["go1", "tiangou"]
    c = client()
    exp = c.get_experiment_by_name("tiangou-robots")
    parents = c.search_runs([exp.experiment_id], "tags.mlflow.runName = 'robots'", order_by=["attributes.start_time DESC"])
    parent = parents[0]
    assert parent.info.status == "FINISHED"
    assert parent.data.tags.get(PREFECT_FLOW_RUN_TAG)
    assert parent.data.params["robots.cards"] == '["go1", "tiangou"]'
    children = c.search_runs([exp.experiment_id], f"tags.mlflow.parentRunId = '{parent.info.run_id}'")
    names = sorted(r.data.tags["mlflow.runName"] for r in children)
    assert names == ["robot:go1", "robot:tiangou"]
    child = next(r for r in children if r.data.tags["mlflow.runName"] == "robot:tiangou")
    assert abs(child.data.metrics["mass_kg"] - 80.0) < 0.1
    files = {f.path for f in c.list_artifacts(child.info.run_id, "urdf")}
    assert files == {"urdf/tiangou.urdf"}
    cards_logged = {f.path for f in c.list_artifacts(child.info.run_id, "model_cards")}
    assert cards_logged == {"model_cards/tiangou.json"}
    top = {f.path for f in c.list_artifacts(parent.info.run_id)}
    assert {"config.yaml", "model_cards.json"} <= top


def test_failed_run_is_marked_failed():
    import pytest

    from tasks.tracking import tracked_run

    with pytest.raises(RuntimeError):
        with tracked_run("tiangou-test", "boom") as run:
            raise RuntimeError("half-way")
    info = client().get_run(run.run_id)
    assert info.info.status == "FAILED"
    assert "half-way" in info.data.tags["error"]
