"""Cross-run cache keys for stage tasks.

Prefect's default policy caches only within one run and TASK_SOURCE hashes only the task's own
lines, so a stage's key here is built from what really determines its output:

- every task parameter: mappings (resolved config sections) and scalars by their canonical JSON,
  existing file paths by the SHA-256 of their *contents* (a path alone hashes as a string),
- the package version and a hash of the library's source (``tiangou/**/*.py``), so an edit to any
  helper a stage calls invalidates its cache,
- the task's name.

Parameters whose name starts with ``_`` (run ids, progress callbacks) are left out of the key.
A task whose result names an entry of the tracking store (a registry version, an evaluation run) uses
:func:`store_cache_key_fn`, which adds the store's URI: the same stage against another MLflow store
(another server, another ``TIANGOU_HOME``) runs again instead of returning a version that store lacks.
"""

from __future__ import annotations

import hashlib
from functools import lru_cache
from pathlib import Path
from typing import Any

from tiangou import __version__
from tiangou.config import stable_hash
from tiangou.paths import PROJECT_ROOT


def file_hash(path: str | Path) -> str:
    """SHA-256 of a file's contents (or of a folder's files, sorted by relative path)."""
    path = Path(path)
    h = hashlib.sha256()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    for f in files:
        h.update(str(f.relative_to(path) if path.is_dir() else f.name).encode())
        with open(f, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
    return h.hexdigest()


@lru_cache(maxsize=1)
def library_hash() -> str:
    """Hash of the library's Python sources (computed once per process)."""
    h = hashlib.sha256()
    for f in sorted((PROJECT_ROOT / "tiangou").rglob("*.py")):
        h.update(str(f.relative_to(PROJECT_ROOT)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _value_key(value: Any) -> Any:
    if isinstance(value, Path) or (isinstance(value, str) and len(value) < 4096 and "\n" not in value):
        p = Path(value)
        try:
            if p.exists():
                return {"file": file_hash(p)}
        except OSError:
            pass
        return str(value)
    if isinstance(value, dict):
        return {str(k): _value_key(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_value_key(v) for v in value]
    return value


def stage_key(task_name: str, parameters: dict[str, Any], store: str | None = None) -> str:
    """The cache key of a stage task called with ``parameters`` (and bound to tracking store ``store``)."""
    payload = {
        "task": task_name,
        "version": __version__,
        "library": library_hash(),
        "params": {k: _value_key(v) for k, v in sorted(parameters.items()) if not k.startswith("_")},
    }
    if store is not None:
        payload["store"] = store
    return f"{task_name}-{stable_hash(payload, 32)}"


def stage_cache_key_fn(context: Any, parameters: dict[str, Any]) -> str:
    """Prefect ``cache_key_fn``: :func:`stage_key` under the running task's name."""
    name = getattr(getattr(context, "task", None), "name", "task")
    return stage_key(name, parameters)


def store_cache_key_fn(context: Any, parameters: dict[str, Any]) -> str:
    """:func:`stage_cache_key_fn` bound to the current tracking store (module docstring)."""
    from tasks.tracking import tracking_uri

    name = getattr(getattr(context, "task", None), "name", "task")
    return stage_key(name, parameters, tracking_uri())


def task_key(task: Any, parameters: dict[str, Any]) -> str:
    """The key ``task`` (a Prefect task using one of the key functions here) gets for ``parameters``."""
    if getattr(task, "cache_key_fn", None) is store_cache_key_fn:
        from tasks.tracking import tracking_uri

        return stage_key(task.name, parameters, tracking_uri())
    return stage_key(task.name, parameters)
