"""docker/compose.yaml: the services the platform needs, wired to each other; validated by docker where it exists."""

from __future__ import annotations

import shutil
import subprocess

import pytest
import yaml

from tiangou.paths import PROJECT_ROOT

COMPOSE = PROJECT_ROOT / "docker" / "compose.yaml"


def test_compose_services_and_wiring():
    data = yaml.safe_load(COMPOSE.read_text())
    services = data["services"]
    assert {"postgres", "mlflow", "prefect-server", "prefect-worker", "dask-scheduler", "dask-worker", "tiangou"} <= set(services)
    mlflow_cmd = " ".join(services["mlflow"]["command"])
    assert "postgresql://" in mlflow_cmd and "--artifacts-destination" in mlflow_cmd and "--workers 1" in mlflow_cmd
    assert any("mlartifacts" in v for v in services["mlflow"]["volumes"])
    assert "postgresql+asyncpg://" in services["prefect-server"]["environment"]["PREFECT_API_DATABASE_CONNECTION_URL"]
    for name in ("prefect-worker", "dask-worker", "tiangou"):
        env = services[name]["environment"]
        assert env["MLFLOW_TRACKING_URI"] == "http://mlflow:5000"
        assert env["PREFECT_API_URL"] == "http://prefect-server:4200/api"
    for svc in services.values():  # published ports bind to loopback only
        for port in svc.get("ports", []):
            assert port.startswith("127.0.0.1:"), port
    assert (PROJECT_ROOT / "docker" / "Dockerfile").exists()


def _compose_cmd():
    if shutil.which("docker"):
        probe = subprocess.run(["docker", "compose", "version"], capture_output=True, text=True)
        if probe.returncode == 0:
            return ["docker", "compose"]
    if shutil.which("docker-compose"):
        return ["docker-compose"]
    return None


def test_docker_compose_config_validates():
    cmd = _compose_cmd()
    if cmd is None:
        pytest.skip("no docker compose client on this machine")
    out = subprocess.run([*cmd, "-f", str(COMPOSE), "config", "--quiet"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
