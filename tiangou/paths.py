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


def state_path() -> Path:
    """Where the generated-state folder is (``$TIANGOU_HOME`` overrides), without creating it."""
    return Path(os.environ.get("TIANGOU_HOME", PROJECT_ROOT / ".tiangou")).resolve()


def state_dir() -> Path:
    """The generated-state folder, created on first use (``$TIANGOU_HOME`` overrides): for writers."""
    path = state_path()
    path.mkdir(parents=True, exist_ok=True)
    return path


def data_dir() -> Path:
    """Small shipped inputs: schemas and sample logs."""
    return PROJECT_ROOT / "data"


#: longest file name most file systems take [bytes]; a temp name is cut to fit
_NAME_MAX = 255


@contextmanager
def atomic_write(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` for the caller to write; on success rename it onto ``path``.

    The temporary name is unique per writer (pid + random), hidden (leading dot) and ends in
    ``.partial``, so two processes writing the same target never share a temp file, and a reader
    of ``path`` sees either the old file or the new one, never a mix. Before the rename the temp
    file's data is fsync'ed, so a crash or power loss right after the rename cannot leave
    ``path`` pointing at an empty or truncated file (the rename can be on disk before the data
    otherwise); after it the folder is fsync'ed (best effort), so the rename itself is durable.
    If the body raises, the temp file is removed and ``path`` keeps its previous content.

    A writer that picks its format from the file name (``savefig``, ``np.save``) must be told the
    format: the temp name ends in ``.partial``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    suffix = f".{os.getpid()}.{uuid.uuid4().hex[:12]}.partial"
    stem = path.name[: _NAME_MAX - len(suffix) - 1]  # a long target name must not push the temp name past NAME_MAX
    tmp = path.with_name(f".{stem}{suffix}")
    try:
        yield tmp
        _fsync_file(tmp)
        os.replace(tmp, path)
        _fsync_dir(path.parent)
    finally:
        tmp.unlink(missing_ok=True)


def _fsync_file(path: Path) -> None:
    """Flush ``path``'s data to disk (a read-only descriptor suffices for fsync on Linux)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(folder: Path) -> None:
    """Flush a folder's entries (a rename) to disk; best effort: some file systems refuse it."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
