"""Real servers on 127.0.0.1 for the tests that need them (started and stopped by PID)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_http(url: str, timeout: float, proc: subprocess.Popen) -> None:
    deadline = time.time() + timeout
    while time.time() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"server exited with {proc.returncode}")
        try:
            with urllib.request.urlopen(url, timeout=2) as r:
                if r.status < 500:
                    return
        except Exception:
            time.sleep(0.5)
    raise TimeoutError(url)


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)


def serve(cmd: list[str], env: dict[str, str], root: Path, health_url: str):
    """Start a server process (log in ``root``), wait for ``health_url``, stop it on exit (by PID)."""
    log = open(root / "server.log", "w")
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        wait_http(health_url, 120, proc)
        yield
    finally:
        stop(proc)
        log.close()


@pytest.fixture(scope="session")
def prefect_server(tmp_path_factory):
    """A real `prefect server start` on 127.0.0.1; yields its API URL."""
    home = tmp_path_factory.mktemp("prefect-server")
    port = free_port()
    env = dict(os.environ, PREFECT_HOME=str(home), PREFECT_SERVER_ANALYTICS_ENABLED="false",
               PREFECT_SERVER_UI_ENABLED="false")
    env.pop("PREFECT_API_URL", None)
    url = f"http://127.0.0.1:{port}/api"
    cmd = [str(BIN / "prefect"), "server", "start", "--host", "127.0.0.1", "--port", str(port), "--no-ui"]
    for _ in serve(cmd, env, home, url + "/health"):
        yield url


def mlflow_server_running(root):
    """A real ``mlflow server --workers 1`` on 127.0.0.1 with its store under ``root``, serving the UI and
    proxying artifacts; yields its URL while it runs (MLflow 3.18 checks the Host header: --allowed-hosts)."""
    port = free_port()
    env = dict(os.environ, MLFLOW_SERVER_ENABLE_JOB_EXECUTION="false")
    url = f"http://127.0.0.1:{port}"
    cmd = [str(BIN / "mlflow"), "server", "--host", "127.0.0.1", "--port", str(port), "--workers", "1",
           "--backend-store-uri", f"sqlite:///{root / 'mlflow.db'}", "--artifacts-destination", str(root / "artifacts"),
           "--allowed-hosts", f"127.0.0.1:{port},localhost:{port}"]
    for _ in serve(cmd, env, root, url + "/health"):
        yield url


@pytest.fixture(scope="session")
def mlflow_server(tmp_path_factory):
    """A real `mlflow server --workers 1` on 127.0.0.1; yields its URL."""
    yield from mlflow_server_running(tmp_path_factory.mktemp("mlflow-server"))
