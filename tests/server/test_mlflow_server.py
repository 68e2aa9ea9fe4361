"""The quick flow logs into a real `mlflow server`; its REST API returns parent, children and artifacts."""

from __future__ import annotations

import json
import os
import subprocess
import urllib.request

import pytest

from tests.flows.conftest import tiny_cli_args
from tests.server.conftest import BIN

pytestmark = pytest.mark.server


def _rest(url: str, path: str, body: dict | None = None) -> dict:
    req = urllib.request.Request(url + path, data=json.dumps(body).encode() if body is not None else None,
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.loads(r.read())


def test_quick_flow_into_mlflow_server(mlflow_server, tmp_path):
    env = dict(os.environ, MLFLOW_TRACKING_URI=mlflow_server, TIANGOU_HOME=str(tmp_path / "state"),
               PREFECT_HOME=str(tmp_path / "state" / "prefect"))
    out = subprocess.run([str(BIN / "tiangou"), "run", "transfer", "--preset", "quick", *tiny_cli_args()], env=env, capture_output=True,
                         text=True, timeout=900)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    exp = _rest(mlflow_server, "/api/2.0/mlflow/experiments/get-by-name?experiment_name=tiangou-transfer")["experiment"]
    runs = _rest(mlflow_server, "/api/2.0/mlflow/runs/search", {"experiment_ids": [exp["experiment_id"]], "max_results": 100})["runs"]
    tags = [{t["key"]: t["value"] for t in r["data"].get("tags", [])} for r in runs]
    parents = [r for r, t in zip(runs, tags, strict=True) if "mlflow.parentRunId" not in t]
    assert len(parents) == 1
    parent = parents[0]["info"]
    assert parent["status"] == "FINISHED"
    children = [r for r, t in zip(runs, tags, strict=True) if t.get("mlflow.parentRunId") == parent["run_id"]]
    assert children and all(c["info"]["status"] == "FINISHED" for c in children)
    top = _rest(mlflow_server, f"/api/2.0/mlflow/artifacts/list?run_id={parent['run_id']}")
    assert {"config.yaml", "summary.json"} <= {f["path"] for f in top["files"]}
    for child in children:
        files = _rest(mlflow_server, f"/api/2.0/mlflow/artifacts/list?run_id={child['info']['run_id']}").get("files", [])
        assert files, f"child {child['info']['run_id']} has no artifacts"


def test_tiangou_ui_serves_and_stops_with_its_process(tmp_path):
    """`tiangou ui` is the MLflow server itself: it answers on 127.0.0.1, and one SIGTERM stops all of it."""
    import signal
    import time
    import urllib.error

    from tests.server.conftest import free_port, wait_http

    port = free_port()
    env = dict(os.environ, TIANGOU_HOME=str(tmp_path / "state"), MLFLOW_TRACKING_URI=f"sqlite:///{tmp_path / 'ui.db'}")
    proc = subprocess.Popen([str(BIN / "tiangou"), "ui", "--port", str(port)], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    url = f"http://127.0.0.1:{port}/health"
    try:
        wait_http(url, 120, proc)
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
        time.sleep(1.0)
        try:
            urllib.request.urlopen(url, timeout=2)
            raise AssertionError("the MLflow server outlived `tiangou ui`")
        except (urllib.error.URLError, ConnectionError):
            pass
    finally:
        if proc.poll() is None:
            proc.kill()
