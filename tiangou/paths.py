"""Where the platform keeps its configuration and its generated state.

- ``conf_dir()``: the YAML configuration (``$TIANGOU_CONF`` or ``<project>/conf``).
- ``atomic_write(path)``: a temporary name to write to, renamed onto ``path`` only when the writing
  succeeded, so a reader never sees half a file (unique per writer, so two processes do not collide).
- ``state_dir()``: everything generated (``$TIANGOU_HOME`` or ``<project>/.tiangou``): the MLflow
  store, Prefect's home, cached stage results, generated URDFs. It is git-ignored and never in the
  user's home directory by surprise.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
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


@contextmanager
def atomic_write(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``, on failure remove it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.partial")
    try:
        yield tmp
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
