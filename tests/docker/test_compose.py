"""docker/compose.yaml: the services the platform needs, wired to each other; validated by docker where it exists.

The services' command lines are parsed by the servers' own CLIs (MLflow's and Dask's click commands), so a
flag that does not exist, or a value it reads differently, fails here rather than at `docker compose up`.
"""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
from urllib.parse import urlparse

import pytest
import yaml

from tiangou.paths import PROJECT_ROOT

COMPOSE = PROJECT_ROOT / "docker" / "compose.yaml"
EXTERNAL_IMAGES = {"postgres"}  # services on a public image; every other one runs the platform image


@pytest.fixture(scope="module")
def services() -> dict:
    return yaml.safe_load(COMPOSE.read_text())["services"]


def _argv(svc: dict) -> list[str]:
    return [*svc.get("entrypoint", []), *svc.get("command", [])]


def _mlflow_params(svc: dict) -> dict:
    from mlflow.cli import server

    argv = _argv(svc)
    assert argv[:2] == ["mlflow", "server"], argv
    return server.make_context("server", argv[2:]).params


def _dask_params(svc: dict) -> tuple[str, dict]:
    from distributed.cli import dask_scheduler, dask_worker

    argv = _argv(svc)
    assert argv[0] == "dask", argv
    command = {"scheduler": dask_scheduler.main, "worker": dask_worker.main}[argv[1]]
    return argv[1], command.make_context(argv[1], argv[2:]).params


def test_compose_services_and_wiring(services):
    assert {"postgres", "mlflow", "prefect-server", "prefect-worker", "dask-scheduler", "dask-worker", "tiangou"} <= set(services)
    for name in ("prefect-worker", "dask-worker", "tiangou"):
        env = services[name]["environment"]
        assert env["MLFLOW_TRACKING_URI"] == "http://mlflow:5000"
        assert env["PREFECT_API_URL"] == "http://prefect-server:4200/api"
        assert env["TIANGOU_HOME"] == "/state"
        assert any(v.startswith("state:/state") for v in services[name]["volumes"])
    assert (PROJECT_ROOT / "docker" / "Dockerfile").exists()


def test_databases_match_postgres_and_its_init_script(services):
    pg_env = services["postgres"]["environment"]
    created = set(re.findall(r"CREATE DATABASE (\w+)", (PROJECT_ROOT / "docker" / "postgres-init.sql").read_text()))
    databases = {pg_env["POSTGRES_DB"], *created}
    mlflow = urlparse(_mlflow_params(services["mlflow"])["backend_store_uri"])
    prefect = urlparse(services["prefect-server"]["environment"]["PREFECT_API_DATABASE_CONNECTION_URL"])
    assert prefect.scheme == "postgresql+asyncpg"
    assert mlflow.scheme == "postgresql"
    for url in (mlflow, prefect):
        assert url.hostname == "postgres" and url.username == pg_env["POSTGRES_USER"], url
        assert url.password == pg_env["POSTGRES_PASSWORD"]
    assert mlflow.path.lstrip("/") == pg_env["POSTGRES_DB"]
    assert prefect.path.lstrip("/") in databases and prefect.path != mlflow.path


def test_mlflow_server_accepts_its_compose_hostname(services):
    from mlflow.server.security_utils import is_allowed_host_header

    svc = services["mlflow"]
    params = _mlflow_params(svc)
    assert params["workers"] == "1"
    assert params["backend_store_uri"].startswith("postgresql://")
    assert any(v.startswith("mlartifacts:") and v.split(":")[1] == params["artifacts_destination"]
               for v in svc["volumes"])
    assert svc["environment"]["MLFLOW_SERVER_ENABLE_JOB_EXECUTION"] == "false"
    assert params["allowed_hosts"], "without --allowed-hosts MLflow refuses Host: mlflow:5000"
    hosts = [h.strip() for h in params["allowed_hosts"].split(",")]  # as MLflow's security_utils splits it
    assert {"mlflow", "mlflow:5000", "localhost:5000", "127.0.0.1:5000"} <= set(hosts)
    for host in ("mlflow:5000", "localhost:5000", "127.0.0.1:5000"):
        assert is_allowed_host_header(hosts, host), host
    assert not is_allowed_host_header(hosts, "evil.example:5000")


def test_prefect_server_and_worker(services):
    server = services["prefect-server"]
    assert _argv(server)[:3] == ["prefect", "server", "start"]
    assert server["environment"]["PREFECT_SERVER_ANALYTICS_ENABLED"] == "false"
    worker = _argv(services["prefect-worker"])
    assert worker[:3] == ["prefect", "worker", "start"]
    assert worker[worker.index("--pool") + 1] == "local" and worker[worker.index("--type") + 1] == "process"
    workers = [n for n, s in services.items() if _argv(s)[:3] == ["prefect", "worker", "start"]]
    assert workers == ["prefect-worker"]


def test_depends_on_waits_for_health(services):
    for name, svc in services.items():
        deps = svc.get("depends_on", {})
        assert isinstance(deps, dict), f"{name}: depends_on as a list waits for nothing ({deps})"
        for dep, spec in deps.items():
            assert dep in services, (name, dep)
            assert spec.get("condition") == "service_healthy", (name, dep, spec)
            assert "healthcheck" in services[dep], f"{name} waits for {dep}, which has no healthcheck"


def test_healthchecks_are_runnable(services):
    for name, svc in services.items():
        if "healthcheck" not in svc:
            continue
        test = svc["healthcheck"]["test"]
        assert test[0] in ("CMD", "CMD-SHELL"), (name, test)
        if test[:3] == ["CMD", "python", "-c"]:
            ast.parse(test[3])  # a one-liner python can run (the images have python, not curl)
    # each probe asks the port its server listens on
    assert ":5000/health" in services["mlflow"]["healthcheck"]["test"][-1]
    assert ":4200/api/health" in services["prefect-server"]["healthcheck"]["test"][-1]
    _, sched = _dask_params(services["dask-scheduler"])
    assert f", {sched['port']})" in services["dask-scheduler"]["healthcheck"]["test"][-1]


def test_one_image_built_once(services):
    built = {n: s for n, s in services.items() if "build" in s}
    assert len(built) == 1, f"services with build: {sorted(built)}"
    (builder,) = built.values()
    image = builder.get("image")
    assert image, "the built service names its image, so the others can reuse it"
    context = (COMPOSE.parent / builder["build"]["context"]).resolve()
    assert context == PROJECT_ROOT
    assert (context / builder["build"]["dockerfile"]).is_file()
    for name, svc in services.items():
        if name not in EXTERNAL_IMAGES:
            assert svc.get("image") == image, name


def test_dask_topology(services):
    schedulers, workers = [], []
    for name, svc in services.items():
        if _argv(svc)[:1] == ["dask"]:
            kind, params = _dask_params(svc)
            (schedulers if kind == "scheduler" else workers).append((name, svc, params))
    assert [n for n, _, _ in schedulers] == ["dask-scheduler"]
    port = schedulers[0][2]["port"]
    total = 0
    for name, svc, params in workers:
        assert params["nthreads"] == 1, name
        assert params["scheduler"] == f"tcp://dask-scheduler:{port}", name
        total += int(params["n_workers"] or 1) * int(svc.get("deploy", {}).get("replicas", 1))
    assert total == 2, f"{total} Dask workers, the topology has two"


def test_dask_address_where_flows_run(services):
    _, params = _dask_params(services["dask-scheduler"])
    for name in ("tiangou", "prefect-worker"):
        assert services[name]["environment"]["TIANGOU_DASK_ADDRESS"] == f"tcp://dask-scheduler:{params['port']}"


def test_ports_loopback_only(services):
    published = []
    for svc in services.values():
        for port in svc.get("ports", []):
            assert isinstance(port, str) and port.startswith("127.0.0.1:"), port
            published.append(int(port.split(":")[1]))
    assert sorted(published) == [4200, 5000, 8786, 8787]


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
