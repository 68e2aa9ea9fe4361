"""Project-local defaults for Prefect and MLflow, overridable by the usual environment variables.

- ``PREFECT_HOME`` defaults to ``<state>/prefect`` (Prefect's ephemeral API keeps its SQLite there);
  ``PREFECT_API_URL`` is left alone, so setting it points every flow at a real server.
- ``MLFLOW_TRACKING_URI`` defaults to ``sqlite:///<state>/mlflow.db``; artifacts of experiments
  created on that store go to ``<state>/mlartifacts``.

``<state>`` is ``$TIANGOU_HOME`` or ``<project>/.tiangou`` (:func:`tiangou.paths.state_dir`).
"""

from __future__ import annotations

import os
from pathlib import Path

from tiangou.paths import state_dir, state_path


def default_tracking_uri() -> str:
    return f"sqlite:///{state_path() / 'mlflow.db'}"


def artifact_root() -> Path:
    path = state_dir() / "mlartifacts"
    path.mkdir(parents=True, exist_ok=True)
    return path


def configure_environment() -> None:
    """Set the defaults above where the user has not set them (names only: no folder is made here)."""
    state = state_path()
    os.environ.setdefault("PREFECT_HOME", str(state / "prefect"))
    os.environ.setdefault("MLFLOW_TRACKING_URI", default_tracking_uri())
    os.environ.setdefault("PREFECT_LOGGING_LEVEL", "WARNING")
    os.environ.setdefault("PREFECT_SERVER_ANALYTICS_ENABLED", "false")
    # only stage tasks persist (as JSON, tasks.stage_store); nothing else is pickled into the shared folder
    os.environ.setdefault("PREFECT_RESULTS_PERSIST_BY_DEFAULT", "false")
    os.environ.setdefault("PREFECT_LOCAL_STORAGE_PATH", str(state / "prefect" / "storage"))
    os.environ.setdefault("MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR", "false")
    # the ephemeral server needs more than its default 20 s to start on a loaded 2-core machine
    os.environ.setdefault("PREFECT_SERVER_EPHEMERAL_STARTUP_TIMEOUT_SECONDS", "120")
    # a tracking server that restarts or drops a request mid-flow: MLflow's client retries every call
    # (connection refused included), backing off 1, 2, 4 ... 64 s — at most ~2 min, then the stage fails
    os.environ.setdefault("MLFLOW_HTTP_REQUEST_MAX_RETRIES", "7")
    os.environ.setdefault("MLFLOW_HTTP_REQUEST_BACKOFF_FACTOR", "1")
    os.environ.setdefault("MLFLOW_HTTP_REQUEST_BACKOFF_JITTER", "0.5")
    # the CLI prints its own links (tiangou ui); MLflow's "View run at" line per run is noise
    os.environ.setdefault("MLFLOW_SUPPRESS_PRINTING_URL_TO_STDOUT", "true")
    # mlflow's sqlite store logs alembic migrations at INFO on first use; keep the CLI quiet
    os.environ.setdefault("MLFLOW_LOGGING_LEVEL", "WARNING")


def prepare_state() -> None:
    """Make the state folder and Prefect's home: Prefect makes its home when it is imported (without parents),
    the embedded MLflow store its database file in the state folder. Called by :mod:`flows` before its flows
    import Prefect; a process that imports only :mod:`tasks` writes nothing until a stage writes."""
    state_dir()
    Path(os.environ.get("PREFECT_HOME", str(state_path() / "prefect"))).mkdir(parents=True, exist_ok=True)


def _stores_record() -> dict[str, str]:
    """What the embedded stores were last initialised for: their locations and the versions whose schemas they
    hold (a new MLflow or Prefect, another store, or a deleted database file calls for a new check)."""
    from importlib.metadata import version

    uri = os.environ.get("MLFLOW_TRACKING_URI", default_tracking_uri())
    record = {"mlflow_uri": uri, "mlflow": version("mlflow")}
    if not os.environ.get("PREFECT_API_URL"):
        record.update({"prefect_home": os.environ.get("PREFECT_HOME", ""), "prefect": version("prefect"),
                       "prefect_db": os.environ.get("PREFECT_API_DATABASE_CONNECTION_URL", "")})
    return record


def _store_files(record: dict[str, str]) -> list[Path]:
    files = []
    if record["mlflow_uri"].startswith("sqlite:///"):
        files.append(Path(record["mlflow_uri"][len("sqlite:///"):]))
    if "prefect" in record and not record["prefect_db"]:
        files.append(Path(record["prefect_home"]) / "prefect.db")
    return files


def _initialised(stamp: Path, record: dict[str, str]) -> bool:
    import json

    try:
        done = json.loads(stamp.read_text())
    except (OSError, ValueError):
        return False
    return done == record and all(f.exists() for f in _store_files(record))


def initialise_stores() -> None:
    """Create or migrate the embedded stores once, under a file lock; later starts read one small record.

    Two flows started at once on a fresh state folder would otherwise both run MLflow's (and
    Prefect's) SQLite migrations concurrently and one would fail. A real server (``http…`` URIs,
    ``PREFECT_API_URL``, the CLI's local Prefect server of :mod:`flows.local_server`) migrates itself,
    so only the embedded stores are touched. What was initialised is recorded in
    ``<state>/.stores.json`` (store locations, MLflow and Prefect versions): while it matches and the
    database files exist, nothing is imported or opened here (MLflow still checks its schema revision
    when the first client opens the store).
    """
    import fcntl
    import json

    record = _stores_record()
    uri = record["mlflow_uri"]
    if not uri.startswith("sqlite:") and "prefect" not in record:
        return
    stamp = state_dir() / ".stores.json"
    if _initialised(stamp, record):
        return
    lock_path = state_dir() / ".stores.lock"
    with open(lock_path, "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if _initialised(stamp, record):  # another process did it while this one waited
                return
            if uri.startswith("sqlite:"):
                from mlflow import MlflowClient

                MlflowClient(uri).search_experiments(max_results=1)
            if "prefect" in record:
                import asyncio

                from prefect.server.database import provide_database_interface

                asyncio.run(provide_database_interface().create_db())
            part = stamp.with_name(f".stores.{os.getpid()}.part")
            part.write_text(json.dumps(record, indent=1))
            part.replace(stamp)
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
