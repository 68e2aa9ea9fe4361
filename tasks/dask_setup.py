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

from tiangou.errors import ConfigError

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

    from tasks.import_times import IMPORTED_AT, install

    install()  # a worker started without the preload records its imports from its first check on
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


#: where a trial's results go: a worker that has its own value must have the flow's (no silent mix-up)
WORKER_ENV_MUST_MATCH = ("TIANGOU_HOME", "MLFLOW_TRACKING_URI", "PREFECT_API_URL", "PREFECT_LOCAL_STORAGE_PATH")


def _env_of(keys: list[str]) -> dict[str, str | None]:
    return {k: os.environ.get(k) for k in keys}


def _set_missing(env: dict[str, str]) -> None:
    for k, v in env.items():
        os.environ.setdefault(k, v)


def existing_cluster_workers(address: str) -> int:
    """The worker count of the scheduler at ``address``, after checking its workers' environment.

    A worker that already has a value of :data:`WORKER_ENV_MUST_MATCH` (the stack's workers do) must have
    this flow's: other values are refused, not overwritten, since shared workers serve other flows too.
    What a worker lacks is set from this flow's environment (a bare ``dask worker``).
    """
    from distributed import Client

    mine = worker_env()
    check_worker_code(address)
    with Client(address, timeout=30) as client:
        theirs = client.run(_env_of, sorted(mine))
        for worker, env in sorted(theirs.items()):
            for key in WORKER_ENV_MUST_MATCH:
                if env.get(key) and mine.get(key) and env[key] != mine[key]:
                    raise ConfigError(
                        f"the Dask worker {worker} of {address} runs with {key}={env[key]}, this flow with "
                        f"{key}={mine[key]}: trials would be recorded elsewhere. Start the flow in the stack's "
                        f"environment (eval \"$(tiangou services env)\", the same TIANGOU_HOME) or use workers of "
                        f"your own (bo.dask_address=null, bo.workers=N)")
        client.run(_set_missing, mine)
        return max(1, len(client.scheduler_info().get("workers", {})))


def shared_prefect_api() -> None:
    """Start Prefect's ephemeral API once in this process and point ``PREFECT_API_URL`` at it, so Dask
    worker processes report to it instead of each starting a server of their own."""
    if os.environ.get("PREFECT_API_URL"):
        return
    from prefect.server.api.server import SubprocessASGIServer

    server = SubprocessASGIServer()
    # generous: on a loaded 2-core machine the server's first start (SQLite migrations) can take a minute
    server.start(timeout=int(os.environ.get("PREFECT_SERVER_EPHEMERAL_STARTUP_TIMEOUT_SECONDS", "180")))
    os.environ["PREFECT_API_URL"] = server.api_url
