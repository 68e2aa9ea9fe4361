"""The lock of a BO study's state file: one writing session at a time, saves serialised.

``<study>.json.lock`` is held with ``fcntl.flock`` (the kernel drops it when its process dies) and
names its holder (pid, host, since). A *session* lock (:meth:`tiangou.bo.study.Study.locked`) is held
for a whole study; a *save* lock only while one save writes. The study file's ``revision``
(:func:`disk_revision`) lets a save tell whether the file changed since it was read.
"""

from __future__ import annotations

import fcntl
import json
import os
import socket
import time
from pathlib import Path
from typing import Any

from tiangou.errors import DataError, InUseError

#: a save of a study opened without :meth:`Study.locked` waits this long [s] for another save to finish
SAVE_LOCK_TIMEOUT_S = 10.0


def lock_path(path: str | Path) -> Path:
    """The lock file of study file ``path``: ``<path>.lock`` beside it."""
    path = Path(path)
    return path.with_name(path.name + ".lock")


class StudyLock:
    """An exclusive ``flock`` on ``<study>.lock``, held from :meth:`acquire` to :meth:`release`.

    mode: ``"session"`` (a writer holding the study for a whole run) or ``"save"`` (one save). The
    holder writes its pid, host, mode and start time into the lock file, for the message another
    writer gets. A save never waits for a session (it would wait for the whole run).
    """

    def __init__(self, path: str | Path, mode: str = "session"):
        self.path, self.mode = Path(path), mode
        self.fd: int | None = None

    def acquire(self, timeout: float = 0.0) -> StudyLock:

        lp = lock_path(self.path)
        lp.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(lp, os.O_RDWR | os.O_CREAT, 0o644)
        deadline = time.monotonic() + max(0.0, timeout)
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                holder = _read_holder(fd)
                if time.monotonic() >= deadline or (self.mode == "save" and holder.get("mode") == "session"):
                    os.close(fd)
                    raise InUseError(f"{self.path}: the study is open for writing by another process "
                                     f"({_describe(holder)}); wait for it to finish, or give this run a study of "
                                     f"its own (--set bo.study=NAME)") from None
                time.sleep(0.05)
        info = {"pid": os.getpid(), "host": socket.gethostname(), "mode": self.mode,
                "since": time.strftime("%Y-%m-%d %H:%M:%S")}
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(info).encode(), 0)
        self.fd = fd
        return self

    def release(self) -> None:
        if self.fd is None:
            return

        fd, self.fd = self.fd, None
        try:
            os.ftruncate(fd, 0)  # no stale holder in the file while nobody holds it
            fcntl.flock(fd, fcntl.LOCK_UN)
        finally:
            os.close(fd)

    def __enter__(self) -> StudyLock:
        return self if self.fd is not None else self.acquire()

    def __exit__(self, *exc: Any) -> None:
        self.release()


def _read_holder(fd: int) -> dict[str, Any]:
    try:
        return json.loads(os.pread(fd, 4096, 0).decode() or "{}")
    except (OSError, ValueError):
        return {}


def _describe(holder: dict[str, Any]) -> str:
    if not holder:
        return "holder unknown"
    return f"pid {holder.get('pid')} on {holder.get('host')}, {holder.get('mode')} since {holder.get('since')}"


def disk_revision(path: Path) -> str | None:
    """The ``revision`` stamp of the study file at ``path`` (None: no file, or a file without one)."""
    try:
        return json.loads(path.read_text()).get("revision")
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as exc:
        raise DataError(f"{path}: not a readable study state ({exc})") from None
