"""Where the platform keeps its configuration and its generated state.

- ``conf_dir()``: the YAML configuration (``$TIANGOU_CONF`` or ``<project>/conf``).
- ``state_dir()``: everything generated (``$TIANGOU_HOME`` or ``<project>/.tiangou``): the MLflow
  store, Prefect's home, cached stage results, generated URDFs. It is git-ignored and never in the
  user's home directory by surprise.
"""

from __future__ import annotations

import os
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parents[1]


def conf_dir() -> Path:
    """The configuration folder (``$TIANGOU_CONF`` overrides ``<project>/conf``)."""
    return Path(os.environ.get("TIANGOU_CONF", PROJECT_ROOT / "conf")).resolve()


def state_dir() -> Path:
    """The generated-state folder, created on first use (``$TIANGOU_HOME`` overrides)."""
    path = Path(os.environ.get("TIANGOU_HOME", PROJECT_ROOT / ".tiangou")).resolve()
    path.mkdir(parents=True, exist_ok=True)
    return path


def data_dir() -> Path:
    """Small shipped inputs: schemas and sample logs."""
    return PROJECT_ROOT / "data"
