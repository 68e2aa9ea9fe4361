"""Cache keys of stages whose result lives in the tracking store follow the store."""

from __future__ import annotations


def test_registry_bound_stages_rerun_against_another_store(monkeypatch, tmp_path):
    from tasks.caching import task_key
    from tasks.evaluate import bundle_evaluation_task
    from tasks.retarget import retarget_cell
    from tasks.train import export_task

    tasks = {"export-policy": export_task, "evaluate-bundle": bundle_evaluation_task, "retarget-cell": retarget_cell}
    (tmp_path / "model.pt").write_bytes(b"weights")
    params = {"checkpoint": tmp_path / "model.pt", "source_clip": tmp_path / "model.pt", "ppo": {"a": 1}}
    monkeypatch.setenv("MLFLOW_TRACKING_URI", "sqlite:////tmp/one/mlflow.db")
    import inspect

    def own(t):  # each task's own parameters
        return {k: v for k, v in params.items() if k in inspect.signature(t.fn).parameters}

    one = {name: task_key(t, own(t)) for name, t in tasks.items()}
    monkeypatch.setenv("MLFLOW_TRACKING_URI", "http://127.0.0.1:5999")
    two = {name: task_key(t, own(t)) for name, t in tasks.items()}
    assert one["export-policy"] != two["export-policy"]  # a registry version of one store is not in the other
    assert one["evaluate-bundle"] != two["evaluate-bundle"]
    assert one["retarget-cell"] == two["retarget-cell"]  # a retargeted clip is a file: the same in any store
