"""Registering and fetching a policy under one store leaves MLflow's process-wide URI alone: a later
``MlflowClient()`` of the process reads the store it read before (the leak failed an unrelated test in CI)."""

from __future__ import annotations

import os

from tests.deploy.conftest import register_bundle


def _fluent_uri() -> object:
    from mlflow.tracking._tracking_service import utils

    return getattr(utils, "_tracking_uri", None)


def test_register_and_fetch_use_the_callers_store_and_leave_the_process_uri(tiny_bundle, tmp_path, monkeypatch):
    from mlflow import MlflowClient

    from tasks.deploy import fetch_bundle

    session_uri, before = os.environ["MLFLOW_TRACKING_URI"], _fluent_uri()
    other = f"sqlite:///{tmp_path / 'other.db'}"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", other)
    reg = register_bundle(tiny_bundle[0], tmp_path / "export")
    # the version is in the store the caller named, and only there
    assert MlflowClient(other).get_model_version("tiangou-policy", str(reg["version"])).run_id
    assert fetch_bundle("tiangou-policy", str(reg["version"])) == tiny_bundle[0]
    assert _fluent_uri() == before and os.environ["MLFLOW_TRACKING_URI"] == other
    monkeypatch.undo()
    assert MlflowClient().tracking_uri == session_uri
    names = [m.name for m in MlflowClient().search_registered_models()]
    versions = [v.source for v in MlflowClient().search_model_versions("name='tiangou-policy'")] \
        if "tiangou-policy" in names else []
    assert not any(reg["model_uri"] == s for s in versions)
