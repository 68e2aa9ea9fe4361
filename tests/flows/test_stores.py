"""The embedded stores are created or migrated once: later starts read a small record and open nothing."""

from __future__ import annotations

import json

import pytest


def test_stores_are_initialised_once_and_again_when_they_change(tmp_path, monkeypatch):
    import mlflow

    from tasks.settings import initialise_stores

    db = tmp_path / "mlflow.db"
    monkeypatch.setenv("TIANGOU_HOME", str(tmp_path))
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{db}")
    monkeypatch.setenv("PREFECT_API_URL", "http://127.0.0.1:9/api")  # a server migrates itself: MLflow's store only
    opened: list[str] = []
    real = mlflow.MlflowClient

    def counting(uri=None, *a, **k):
        opened.append(str(uri))
        return real(uri, *a, **k)

    monkeypatch.setattr(mlflow, "MlflowClient", counting)
    initialise_stores()
    assert opened == [f"sqlite:///{db}"] and db.exists()
    record = json.loads((tmp_path / ".stores.json").read_text())
    assert record["mlflow_uri"] == f"sqlite:///{db}" and "prefect" not in record
    initialise_stores()
    assert len(opened) == 1  # recorded: not opened again
    db.unlink()  # the store went away: checked (and, in a new process, created) again
    initialise_stores()
    assert len(opened) == 2
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{tmp_path / 'other.db'}")  # another store: checked
    initialise_stores()
    assert len(opened) == 3


def test_a_failed_initialisation_records_nothing(tmp_path, monkeypatch):
    import mlflow

    from tasks.settings import initialise_stores

    monkeypatch.setenv("TIANGOU_HOME", str(tmp_path))
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{tmp_path / 'mlflow.db'}")
    monkeypatch.setenv("PREFECT_API_URL", "http://127.0.0.1:9/api")

    def broken(*a, **k):
        raise RuntimeError("database is locked")

    monkeypatch.setattr(mlflow, "MlflowClient", broken)
    with pytest.raises(RuntimeError, match="locked"):
        initialise_stores()
    assert not (tmp_path / ".stores.json").exists()
