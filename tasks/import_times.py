"""When this process imported each platform module, for the check of long-lived Dask workers.

:data:`IMPORTED_AT` maps a platform module to when this process imported it [s since the epoch]: a module
whose source is newer than that runs old code (:func:`tasks.dask_setup.stale_modules` asks the workers of a
scheduler). The record is an audit hook (the ``import`` event fires once per module, when it is first
loaded), installed by :func:`install`: by the stack's Dask workers at start (``--preload tasks.import_times``,
:func:`dask_setup`), else by the first check on a worker. Nothing is installed at import.
"""

from __future__ import annotations

import sys
import time
from typing import Any

#: platform module -> when this process imported it [s since the epoch]
IMPORTED_AT: dict[str, float] = {}
_PLATFORM = ("tiangou", "tasks", "flows")
_installed: list[bool] = []


def _record_import(event: str, args: tuple[Any, ...]) -> None:
    if event == "import" and args and isinstance(args[0], str) and args[0].split(".")[0] in _PLATFORM:
        IMPORTED_AT.setdefault(args[0], time.time())


def install() -> None:
    """Record from now on when each platform module is imported (once per process; a hook cannot be removed)."""
    if not _installed:
        sys.addaudithook(_record_import)
        _installed.append(True)


def installed() -> bool:
    return bool(_installed)


def dask_setup(worker: Any = None) -> None:
    """Dask's preload entry point (``dask worker --preload tasks.import_times``): record from the worker's start."""
    install()
