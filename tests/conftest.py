"""Shared fixtures: every test session (each pytest-xdist worker: a session of its own) gets its own state
folder, MLflow store, Prefect home and local Prefect server."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

_STATE = Path(tempfile.mkdtemp(prefix="tiangou-test-"))
# set before anything imports tasks/ or prefect, so the session never touches the project's state
os.environ["TIANGOU_HOME"] = str(_STATE)
os.environ["PREFECT_HOME"] = str(_STATE / "prefect")
os.environ["MLFLOW_TRACKING_URI"] = f"sqlite:///{_STATE / 'mlflow.db'}"
os.environ.setdefault("PREFECT_LOGGING_LEVEL", "WARNING")
os.environ.pop("PREFECT_API_URL", None)
# CLI commands run in subprocesses share one local Prefect server (flows.local_server); it stops at the end
# of the session (pytest_sessionfinish), or by itself after this long without a command
os.environ.setdefault("TIANGOU_PREFECT_SERVER_IDLE_S", "60")


#: folders whose files share a session fixture worth making once (a browser and the server it drives, the
#: service stack): under pytest-xdist, one worker runs each of them
SHARED = ("browser", "services")


def pytest_collection_modifyitems(config, items):
    """Groups for ``--dist loadgroup`` (make test): a file's tests run on one worker, so its module fixtures
    (a registered policy, a trained checkpoint) are made once, and so do a SHARED folder's."""
    root = Path(__file__).parent
    for item in items:
        rel = Path(item.path).relative_to(root)
        group = rel.parts[0] if len(rel.parts) > 1 and rel.parts[0] in SHARED else rel.as_posix()
        item.add_marker(pytest.mark.xdist_group(group))


def pytest_sessionfinish(session, exitstatus):
    """Stop the session's local Prefect server, if a CLI test started one."""
    from flows.local_server import stop_local_server

    stop_local_server()


def _mlflow_fluent_uri() -> str | None:
    import sys

    if "mlflow" not in sys.modules:
        return None
    from tasks.tracking import fluent_uri

    return fluent_uri()


@pytest.fixture(autouse=True)
def _mlflow_uri_does_not_leak():
    """A test leaves MLflow's process-wide tracking URI as it found it. ``mlflow.set_tracking_uri`` sets a
    global that outlives ``monkeypatch.setenv``: a leak points every later ``MlflowClient()`` of the worker at
    another store (a finished test's server), and the test that fails is an innocent one. Here the leak fails
    its own test."""
    before, env = _mlflow_fluent_uri(), os.environ.get("MLFLOW_TRACKING_URI")
    yield
    after = _mlflow_fluent_uri()
    if after != before:
        from tasks.tracking import restore_fluent_uri

        restore_fluent_uri(before, env)
        pytest.fail(f"the test changed MLflow's process-wide tracking URI from {before!r} to {after!r}")


@pytest.fixture(scope="session")
def state_dir() -> Path:
    """The session's state folder (TIANGOU_HOME)."""
    return _STATE


@pytest.fixture(scope="session")
def go1():
    from tiangou.robots import load_robot

    return load_robot("go1")


@pytest.fixture(scope="session")
def tiangou_spec():
    from tiangou.robots import load_robot

    return load_robot("tiangou")


def _netns_or_skip() -> str:
    """A new network namespace with multicast on its loopback (root only; skips otherwise); its name."""
    import shutil
    import subprocess
    import uuid

    if os.geteuid() != 0 or shutil.which("ip") is None:
        pytest.skip("network namespaces need root and iproute2 (`ip`); run as root to test UDP multicast")
    ns = f"tiangou-test-{uuid.uuid4().hex[:8]}"
    made = subprocess.run(["ip", "netns", "add", ns], capture_output=True, text=True)
    if made.returncode != 0:
        pytest.skip(f"cannot make a network namespace here: {made.stderr.strip()}")
    for cmd in (["ip", "link", "set", "lo", "up"], ["ip", "link", "set", "lo", "multicast", "on"],
                ["ip", "route", "add", "224.0.0.0/4", "dev", "lo"]):
        subprocess.run(["ip", "netns", "exec", ns, *cmd], check=True)
    return ns


@pytest.fixture
def netns():
    """A network namespace of the test's own for LCM over UDP multicast, removed afterwards."""
    import subprocess

    ns = _netns_or_skip()
    yield ns
    subprocess.run(["ip", "netns", "delete", ns], capture_output=True)
