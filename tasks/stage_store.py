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
  second waits and then reads the first one's record. The locks are ``flock`` locks on files beside
  the records (:class:`StateLockManager`), so they hold across processes and across Dask workers sharing
  the folder, with or without a Prefect server (Prefect's servers keep no result locks; its Redis lock
  manager is the alternative for many machines without a shared folder), and the kernel releases the
  locks of a process that dies (a flow or worker killed with SIGKILL leaves nothing blocked).

:func:`stage_task` is the decorator every cached stage uses.
"""

from __future__ import annotations

import fcntl
import functools
import json
import os
import socket
import threading
import time
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from prefect import task
from prefect.cache_policies import CacheKeyFnPolicy
from prefect.locking.protocol import LockManager
from prefect.serializers import Serializer
from prefect.transactions import IsolationLevel
from pydantic import Field

from tasks.caching import stage_cache_key_fn, store_cache_key_fn
from tiangou.errors import UnsafeRecord

SERIALIZER_TYPE = "tiangou-json"
_POLL_S = 0.1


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


class StateLockManager(LockManager):
    """Advisory ``flock`` locks on ``<storage>/.locks/<key>.lock`` (beside the records they guard).

    The kernel holds the lock for the open file, so a process that dies — SIGKILL, a lost Dask worker —
    releases its locks with it: there is no stale lock to detect, on any host or container sharing the
    folder (on a network file system, as far as its ``flock`` goes). Two transactions of one process
    exclude each other too (each opens the file afresh). The files themselves stay (a few bytes each):
    deleting a lock file another process is about to lock would break the exclusion.

    Held locks are registered per process (shared by copies of the manager, which Prefect may make).
    """

    _held: ClassVar[dict[str, tuple[str, int]]] = {}  #: lock path -> (holder, fd), this process
    _guard: ClassVar[threading.Lock] = threading.Lock()

    def __init__(self, directory: Path | None = None) -> None:
        self._directory = directory

    def __deepcopy__(self, memo: dict) -> StateLockManager:
        return self

    @property
    def directory(self) -> Path:
        path = self._directory or storage_path() / ".locks"
        path.mkdir(parents=True, exist_ok=True)
        return path

    def _path(self, key: str) -> str:
        return str(self.directory / f"{key}.lock")

    def _try(self, path: str) -> int | None:
        """An fd holding the exclusive lock of ``path``, or None if another holder has it."""
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            return None
        return fd

    def acquire_lock(self, key: str, holder: str, acquire_timeout: float | None = None,
                     hold_timeout: float | None = None) -> bool:
        path = self._path(key)
        deadline = None if acquire_timeout is None else time.monotonic() + acquire_timeout
        while True:
            with self._guard:
                held = self._held.get(path)
                if held is not None and held[0] == holder:
                    return True
                fd = self._try(path) if held is None else None
                if fd is not None:
                    os.ftruncate(fd, 0)
                    os.write(fd, json.dumps({"holder": holder, "host": socket.gethostname(), "pid": os.getpid(),
                                             "since": time.time()}).encode())
                    self._held[path] = (holder, fd)
            if fd is not None:
                try:  # the record may have been swapped while we waited: check it now that nobody can write it
                    check_record(key)
                except UnsafeRecord:
                    self.release_lock(key, holder)
                    raise
                return True
            if deadline is not None and time.monotonic() >= deadline:
                return False
            time.sleep(_POLL_S)

    async def aacquire_lock(self, key: str, holder: str, acquire_timeout: float | None = None,
                            hold_timeout: float | None = None) -> bool:
        import anyio

        return await anyio.to_thread.run_sync(self.acquire_lock, key, holder, acquire_timeout, hold_timeout)

    def release_lock(self, key: str, holder: str) -> None:
        path = self._path(key)
        with self._guard:
            held = self._held.get(path)
            if held is None or held[0] != holder:
                return  # released already (Prefect may release twice), or not this holder's to release
            del self._held[path]
            fcntl.flock(held[1], fcntl.LOCK_UN)
            os.close(held[1])

    def release_all(self, key: str) -> None:
        """Drop this process's lock on ``key`` whoever holds it here (a transaction that ended without
        releasing: Prefect skips the release when a cache hit fails after its lock was taken)."""
        path = self._path(key)
        with self._guard:
            held = self._held.pop(path, None)
        if held is not None:
            fcntl.flock(held[1], fcntl.LOCK_UN)
            os.close(held[1])

    def is_locked(self, key: str, use_cache: bool = False) -> bool:
        path = self._path(key)
        with self._guard:
            if path in self._held:
                return True
            fd = self._try(path)
        if fd is None:
            return True
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)
        return False

    def is_lock_holder(self, key: str, holder: str) -> bool:
        held = self._held.get(self._path(key))
        return held is not None and held[0] == holder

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
