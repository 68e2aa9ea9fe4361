"""Task runners for scale-out: local threads by default, Dask through prefect-dask when asked.

- ``workers <= 1`` and no address: Prefect's default thread-pool runner (in-process).
- ``workers > 1``: a Dask ``LocalCluster`` of that many single-threaded worker *processes*.
- ``dask_address="tcp://host:8786"``: an existing Dask scheduler (the one ``tiangou services up`` or
  docker/compose.yaml starts). Without one, ``$TIANGOU_DASK_ADDRESS`` (set by ``tiangou services env``)
  is the default whenever a flow scales out (``workers > 1``).

Dask workers are separate processes: each would start its own ephemeral Prefect server and its own
MLflow default unless told otherwise, so the environment they need (``PREFECT_API_URL`` when set,
``MLFLOW_TRACKING_URI``, ``PREFECT_HOME``, ``TIANGOU_HOME``) is passed to every worker.
"""

from __future__ import annotations

import logging
import os
import time
from typing import Any

FORWARDED_ENV = ("PREFECT_API_URL", "MLFLOW_TRACKING_URI", "PREFECT_HOME", "TIANGOU_HOME", "TIANGOU_CONF",
                 "PREFECT_LOCAL_STORAGE_PATH", "PREFECT_RESULTS_PERSIST_BY_DEFAULT", "PREFECT_LOGGING_LEVEL",
                 "MLFLOW_HTTP_REQUEST_MAX_RETRIES", "MLFLOW_HTTP_REQUEST_BACKOFF_FACTOR",
                 "MLFLOW_HTTP_REQUEST_BACKOFF_JITTER", "MLFLOW_SUPPRESS_PRINTING_URL_TO_STDOUT")


def worker_env() -> dict[str, str]:
    """The environment variables every Dask worker must share with the flow's process."""
    return {k: os.environ[k] for k in FORWARDED_ENV if k in os.environ}


def default_dask_address(dask_address: str | None, workers: int) -> str | None:
    """``dask_address``, else ``$TIANGOU_DASK_ADDRESS`` when the flow scales out (``workers > 1``), else None."""
    if dask_address:
        return dask_address
    return (os.environ.get("TIANGOU_DASK_ADDRESS") or None) if workers > 1 else None


def make_task_runner(workers: int = 1, dask_address: str | None = None) -> Any:
    """A Prefect task runner for ``workers`` local Dask workers or an existing scheduler, else None."""
    dask_address = default_dask_address(dask_address, workers)
    if dask_address is None and workers <= 1:
        return None
    from prefect_dask import DaskTaskRunner

    env = worker_env()
    if dask_address:
        check_worker_code(dask_address)
        return DaskTaskRunner(address=dask_address)
    return DaskTaskRunner(
        cluster_class="distributed.LocalCluster",
        cluster_kwargs={"n_workers": workers, "threads_per_worker": 1, "processes": True,
                        "dashboard_address": None, "host": "127.0.0.1", "env": env,
                        "silence_logs": logging.WARNING},
    )


def stale_modules() -> list[str]:
    """Platform modules this process imported whose source changed on disk after it imported them."""
    import sys
    from pathlib import Path

    from tasks import IMPORTED_AT

    with open("/proc/self/stat") as fh:  # modules imported before the record began: the process's start
        start_ticks = int(fh.read().rsplit(")", 1)[1].split()[19])
    with open("/proc/uptime") as fh:
        uptime = float(fh.read().split()[0])
    started = time.time() - uptime + start_ticks / os.sysconf("SC_CLK_TCK")
    out = []
    for name, module in list(sys.modules.items()):
        path = getattr(module, "__file__", None)
        if name.split(".")[0] in ("tiangou", "tasks", "flows") and path:
            try:
                if Path(path).stat().st_mtime > IMPORTED_AT.get(name, started):
                    out.append(name)
            except OSError:
                continue
    return sorted(out)


def check_worker_code(address: str) -> None:
    """Refuse a scheduler whose workers run platform code edited since they started (long-lived workers, such
    as the stack's, keep what they imported: their results would be cached under the new code's keys)."""
    from distributed import Client

    from tiangou.errors import ConfigError

    with Client(address, timeout=30) as client:
        stale = {w: mods for w, mods in client.run(stale_modules).items() if mods}
    if stale:
        worker, mods = sorted(stale.items())[0]
        raise ConfigError(f"the Dask workers at {address} run platform code edited since they started ({worker}: "
                          f"{', '.join(mods[:5])}{' ...' if len(mods) > 5 else ''}): restart them "
                          f"(`tiangou services down --only dask-workers`, then `tiangou services up`)")
