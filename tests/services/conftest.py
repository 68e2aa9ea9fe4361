"""The service stack of ``tiangou services up`` (MLflow and Prefect servers on PostgreSQL, a Prefect worker,
a Dask scheduler with two workers), started once for this folder's tests on free ports, with databases of
its own (dropped afterwards). Skipped, with the reason, where PostgreSQL is not reachable."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import urllib.request
import uuid
from pathlib import Path

import pytest

from tasks.services import StackConfig, down, drop_database, postgres_reachable, up

BIN = Path(sys.executable).parent
POSTGRES = os.environ.get("TIANGOU_TEST_POSTGRES", "postgresql://postgres@127.0.0.1:5432")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def stack(tmp_path_factory):
    why = postgres_reachable(POSTGRES)
    if why:
        pytest.skip(f"{why}: the service-stack tests need PostgreSQL on 127.0.0.1:5432 (trust auth)")
    home = tmp_path_factory.mktemp("stack-home")
    tag = uuid.uuid4().hex[:8]
    dask_port = free_port()
    cfg = StackConfig(postgres=POSTGRES, mlflow_db=f"tiangou_test_mlflow_{tag}", prefect_db=f"tiangou_test_prefect_{tag}",
                      mlflow_port=free_port(), prefect_port=free_port(), dask_port=dask_port,
                      dask_dashboard_port=free_port(), home=str(home / "services"))
    saved = os.environ.get("TIANGOU_HOME")
    os.environ["TIANGOU_HOME"] = str(home)  # the workers' state folder: the one the flows below share
    try:
        running = up(cfg, echo=lambda m: None)
    except BaseException:
        down(cfg, echo=lambda m: None)
        raise
    finally:
        if saved is None:
            os.environ.pop("TIANGOU_HOME", None)
        else:
            os.environ["TIANGOU_HOME"] = saved
    try:
        yield {"config": cfg, "stack": running, "home": home}
    finally:
        down(cfg, echo=lambda m: None)
        for db in (cfg.mlflow_db, cfg.prefect_db):
            try:
                drop_database(POSTGRES, db)
            except Exception:  # noqa: BLE001 - a leftover test database is not a test failure
                pass


def stack_env(stack, **extra: str) -> dict[str, str]:
    """A flow process's environment on the stack (its state folder shared with the Dask workers)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PREFECT_", "MLFLOW_"))}
    env.update(stack["config"].env(), TIANGOU_HOME=str(stack["home"]), **extra)
    return env


def rest(base: str, path: str, body: dict | None = None) -> dict:
    req = urllib.request.Request(base + path, data=json.dumps(body).encode() if body is not None else None,
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=60) as r:
        return json.loads(r.read())


def runs_of(base: str, experiment: str) -> list[dict]:
    """Every run of ``experiment`` on the MLflow server at ``base``, with its tags as a dict."""
    try:
        exp = rest(base, f"/api/2.0/mlflow/experiments/get-by-name?experiment_name={experiment}")["experiment"]
    except urllib.error.HTTPError:
        return []
    out, token = [], None
    while True:
        body = {"experiment_ids": [exp["experiment_id"]], "max_results": 1000}
        if token:
            body["page_token"] = token
        page = rest(base, "/api/2.0/mlflow/runs/search", body)
        for r in page.get("runs", []):
            r["tags"] = {t["key"]: t["value"] for t in r["data"].get("tags", [])}
            out.append(r)
        token = page.get("next_page_token")
        if not token:
            return out


def tiangou(args: list[str], env: dict[str, str], **kw) -> subprocess.Popen:
    return subprocess.Popen([str(BIN / "tiangou"), *args], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, **kw)
