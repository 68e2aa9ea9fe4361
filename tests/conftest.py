"""Shared fixtures: every test session gets its own state folder, MLflow store and Prefect home."""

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
