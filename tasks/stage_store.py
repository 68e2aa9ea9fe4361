"""How stage results are stored and shared: JSON records, one computation per key, stale locks broken.

Several flows, Dask workers and people share one state folder (and, on the service stack, one
Prefect server). Three rules keep that safe:

- **JSON, never pickles.** A stage's result is a JSON document (:class:`StageJSONSerializer`:
  plain ``json`` with paths and numpy scalars/arrays converted; anything else is refused when the
  stage *writes*, so a stage cannot quietly persist an object). Before Prefect reads a cached record,
  :func:`check_record` refuses one written with another serializer (a pickle dropped in the shared
  folder is never unpickled): a flow's stage (:func:`flows.stage_runner.run_stage`) stops with an error
  naming the file; a task called directly logs that error (Prefect's "error computing cache key")
  and recomputes without caching.
- **One computation per key** (``SERIALIZABLE`` isolation): a stage takes a lock on its cache key
  before it looks the key up, so two flows asking for the same cell at once compute it once — the
  second waits and then reads the first one's record. The locks are files under
  ``<state>/prefect/locks`` (:class:`StateLockManager`), so they hold across processes and across
  Dask workers on one machine or one shared folder, with or without a Prefect server (Prefect's
  servers keep no result locks; its Redis lock manager is the alternative for many machines).
- **A dead holder's lock is broken.** A lock file records its holder's host and PID; a waiter on
  the same host breaks a lock whose process is gone (a flow killed with SIGKILL would otherwise
  block that cell forever). Locks of another host are waited for, up to their hold timeout.

:func:`stage_task` is the decorator every cached stage uses.
"""

from __future__ import annotations

import functools
import json
import os
import socket
import time
import uuid
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from prefect import task
from prefect.cache_policies import CacheKeyFnPolicy
from prefect.locking.protocol import LockManager
from prefect.serializers import Serializer
from prefect.transactions import IsolationLevel
from pydantic import Field

from tiangou.errors import TiangouError
from tiangou.paths import state_dir

SERIALIZER_TYPE = "tiangou-json"
_POLL_S = 0.1


class UnsafeRecord(TiangouError):
    """A cached stage record was not written by the platform's JSON serializer."""


def _plain(obj: Any) -> Any:
    if isinstance(obj, BaseException):  # a failed stage's record (never a cache hit): its error as text
        return {"error": type(obj).__name__, "message": str(obj)}
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"a stage result must be JSON (dicts, lists, str, numbers, paths, numpy): got "
                    f"{type(obj).__module__}.{type(obj).__qualname__}")


class StageJSONSerializer(Serializer):
    """Stage results as UTF-8 JSON; no object hooks on the way back (no class is ever imported by name)."""

    type: str = Field(default=SERIALIZER_TYPE, frozen=True)

    def dumps(self, obj: Any) -> bytes:
        return json.dumps(obj, default=_plain, allow_nan=True).encode()

    def loads(self, blob: bytes) -> Any:
        return json.loads(blob.decode())


def storage_path() -> Path:
    """Where Prefect keeps stage records: ``PREFECT_LOCAL_STORAGE_PATH`` as Prefect's settings in this process
    hold it (they are read once: a later change of the variable does not move them)."""
    from prefect.settings import get_current_settings

    return Path(get_current_settings().results.local_storage_path)


def record_path(key: str, context: Any = None) -> Path | None:
    """The file Prefect reads the record of ``key`` from: the running task's result store when it is a local
    folder (its default), else ``PREFECT_LOCAL_STORAGE_PATH``; None for a remote storage block."""
    from prefect.filesystems import LocalFileSystem

    store = getattr(context, "result_store", None)
    if store is not None:
        storage = getattr(store, "metadata_storage", None) or getattr(store, "result_storage", None)
        if isinstance(storage, LocalFileSystem):
            return Path(storage._resolve_path(key))
        if storage is not None:
            return None
    return storage_path() / key


def check_record(key: str, context: Any = None) -> None:
    """Refuse the stored record of ``key`` if another serializer wrote it (module docstring)."""
    path = record_path(key, context)
    if path is None:  # a remote storage block the lab configured: its contents are its own to vouch for
        return
    try:
        raw = path.read_bytes()
    except (FileNotFoundError, IsADirectoryError):
        return
    try:
        kind = json.loads(raw)["metadata"]["serializer"]["type"]
    except (ValueError, KeyError, TypeError):
        raise UnsafeRecord(f"{path}: not a stage record (expected Prefect result JSON written by the "
                           f"{SERIALIZER_TYPE!r} serializer); remove it to recompute the stage") from None
    if kind != SERIALIZER_TYPE:
        raise UnsafeRecord(f"{path}: cached record written with serializer {kind!r}, not {SERIALIZER_TYPE!r}: "
                           f"refused (never deserialised); remove it to recompute the stage")


# --- locks ------------------------------------------------------------------------------------------------


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: alive
        return True
    return True


class StateLockManager(LockManager):
    """File locks under ``<state>/prefect/locks`` (resolved at each call: ``TIANGOU_HOME`` may change).

    A lock file is created with its content in one step (written under a unique name, then hard-linked
    onto the lock name, which fails if the lock exists), so a reader never sees an empty lock.
    """

    host: ClassVar[str] = socket.gethostname()

    def __init__(self, directory: Path | None = None) -> None:
        self._directory = directory

    @property
    def directory(self) -> Path:
        path = self._directory or state_dir() / "prefect" / "locks"
        path.mkdir(parents=True, exist_ok=True)
        return path

    def _path(self, key: str) -> Path:
        return self.directory / f"{key}.lock"

    def _info(self, key: str) -> dict[str, Any] | None:
        """The live lock of ``key`` or None; expired locks and locks of dead local processes are removed."""
        path = self._path(key)
        try:
            info = json.loads(path.read_text())
        except FileNotFoundError:
            return None
        except ValueError:  # not ours or damaged: treat as held, until it is removed or expires by age
            age = time.time() - path.stat().st_mtime if path.exists() else 0
            return None if age > 3600 else {"holder": "?", "expires": None}
        expired = info.get("expires") is not None and info["expires"] < time.time()
        dead = info.get("host") == self.host and not _pid_alive(int(info.get("pid", -1)))
        if expired or dead:
            path.unlink(missing_ok=True)
            return None
        return info

    def acquire_lock(self, key: str, holder: str, acquire_timeout: float | None = None,
                     hold_timeout: float | None = None) -> bool:
        deadline = None if acquire_timeout is None else time.monotonic() + acquire_timeout
        while True:
            info = self._info(key)
            if info is not None and info.get("holder") == holder:
                return True
            if info is None:
                path = self._path(key)
                tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}")
                tmp.write_text(json.dumps({"holder": holder, "host": self.host, "pid": os.getpid(),
                                           "expires": None if hold_timeout is None else time.time() + hold_timeout,
                                           "since": time.time()}))
                try:
                    os.link(tmp, path)
                    return True
                except FileExistsError:
                    pass  # somebody else won the race: wait for theirs
                finally:
                    tmp.unlink(missing_ok=True)
            if deadline is not None and time.monotonic() >= deadline:
                return False
            time.sleep(_POLL_S)

    async def aacquire_lock(self, key: str, holder: str, acquire_timeout: float | None = None,
                            hold_timeout: float | None = None) -> bool:
        import anyio

        return await anyio.to_thread.run_sync(self.acquire_lock, key, holder, acquire_timeout, hold_timeout)

    def release_lock(self, key: str, holder: str) -> None:
        info = self._info(key)
        if info is None:
            return  # released already or expired
        if info.get("holder") != holder:
            raise ValueError(f"No lock held by {holder} for transaction with key {key}")
        self._path(key).unlink(missing_ok=True)

    def is_locked(self, key: str, use_cache: bool = False) -> bool:
        return self._info(key) is not None

    def is_lock_holder(self, key: str, holder: str) -> bool:
        info = self._info(key)
        return info is not None and info.get("holder") == holder

    def wait_for_lock(self, key: str, timeout: float | None = None) -> bool:
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.is_locked(key):
            if deadline is not None and time.monotonic() >= deadline:
                return False
            time.sleep(_POLL_S)
        return True

    async def await_for_lock(self, key: str, timeout: float | None = None) -> bool:
        import anyio

        return await anyio.to_thread.run_sync(self.wait_for_lock, key, timeout)


LOCKS = StateLockManager()


def _checked(key_fn: Any) -> Any:
    def key_and_check(context: Any, parameters: dict[str, Any]) -> str:
        key = key_fn(context, parameters)
        check_record(key, context)
        return key

    key_and_check.__name__ = f"checked_{key_fn.__name__}"
    key_and_check.__wrapped__ = key_fn  # type: ignore[attr-defined]
    return key_and_check


def stage_cache_policy(key_fn: Any) -> CacheKeyFnPolicy:
    """``key_fn``'s keys, records checked before reading, SERIALIZABLE under :data:`LOCKS`."""
    return CacheKeyFnPolicy(cache_key_fn=_checked(key_fn)).configure(
        isolation_level=IsolationLevel.SERIALIZABLE, lock_manager=LOCKS)


def stage_task(name: str, *, store_bound: bool = False, **options: Any) -> Any:
    """The Prefect ``@task`` of a cached stage (module docstring); ``store_bound`` for results naming an
    entry of the tracking store (:func:`tasks.caching.store_cache_key_fn`)."""
    from tasks.caching import stage_cache_key_fn, store_cache_key_fn

    key_fn = store_cache_key_fn if store_bound else stage_cache_key_fn
    serializer = StageJSONSerializer()

    def decorate(fn: Any) -> Any:
        @functools.wraps(fn)
        def as_stored(*args: Any, **kwargs: Any) -> Any:
            # a fresh result is what a cache hit will return (paths as strings...), not a richer object
            return serializer.loads(serializer.dumps(fn(*args, **kwargs)))

        return task(name=name, cache_policy=stage_cache_policy(key_fn), persist_result=True,
                    result_serializer=serializer, **options)(as_stored)

    return decorate


def stage_key_fn_of(task_obj: Any) -> Any:
    """The platform key function behind ``task_obj``'s cache policy (None for an uncached task)."""
    fn = getattr(getattr(task_obj, "cache_policy", None), "cache_key_fn", None) or getattr(task_obj, "cache_key_fn", None)
    return getattr(fn, "__wrapped__", fn)
