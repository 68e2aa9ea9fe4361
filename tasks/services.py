"""The lab's service stack on one machine, without Docker: MLflow and Prefect servers on PostgreSQL, a Prefect
process worker, a Dask scheduler with two workers — the topology ``docker/compose.yaml`` declares.

``tiangou services up`` starts what is not running yet, each bound to 127.0.0.1, and waits until each
answers; ``tiangou services down`` stops them (by the PIDs it recorded, process group by process group);
``tiangou services env`` prints the variables that point flows at them::

    eval "$(tiangou services env)"      # MLFLOW_TRACKING_URI, PREFECT_API_URL, TIANGOU_DASK_ADDRESS
    tiangou run transfer --preset quick

State lives under ``<state>/services`` (``$TIANGOU_HOME/services``): ``services.json`` (PIDs, ports, URLs),
one log per service, the MLflow artifact folder and the Prefect server's home. PostgreSQL itself is the
lab's (``--postgres``, default ``postgresql://postgres@127.0.0.1:5432``); the two databases
(``tiangou_mlflow``, ``tiangou_prefect`` by default) are created on first use.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from tiangou.errors import ConfigError, ServiceError
from tiangou.paths import PROJECT_ROOT, state_dir

SERVICES = ("mlflow", "prefect-server", "prefect-worker", "dask-scheduler", "dask-workers")
DEFAULT_POSTGRES = "postgresql://postgres@127.0.0.1:5432"
HOST = "127.0.0.1"


@dataclass
class StackConfig:
    """Where the stack listens and keeps its data."""

    postgres: str = DEFAULT_POSTGRES  #: server URL without a database
    mlflow_db: str = "tiangou_mlflow"
    prefect_db: str = "tiangou_prefect"
    mlflow_port: int = 5000
    prefect_port: int = 4200
    dask_port: int = 8786
    dask_dashboard_port: int = 8787
    dask_workers: int = 2
    work_pool: str = "local"
    home: str = ""  #: the stack's folder (default ``<state>/services``)
    state: str = ""  #: the state folder its workers use (``TIANGOU_HOME`` at ``up``): flows must share it

    @property
    def folder(self) -> Path:
        path = Path(self.home) if self.home else state_dir() / "services"
        path.mkdir(parents=True, exist_ok=True)
        return path

    @property
    def mlflow_uri(self) -> str:
        return f"http://{HOST}:{self.mlflow_port}"

    @property
    def prefect_api(self) -> str:
        return f"http://{HOST}:{self.prefect_port}/api"

    @property
    def dask_address(self) -> str:
        return f"tcp://{HOST}:{self.dask_port}"

    def env(self) -> dict[str, str]:
        """What a flow needs to use this stack."""
        env = {"MLFLOW_TRACKING_URI": self.mlflow_uri, "PREFECT_API_URL": self.prefect_api,
               "TIANGOU_DASK_ADDRESS": self.dask_address}
        return env | ({"TIANGOU_HOME": self.state} if self.state else {})


@dataclass
class Stack:
    config: StackConfig
    pids: dict[str, int] = field(default_factory=dict)
    #: each PID's identity when started (boot id and start time): a PID reused after a reboot or a crash is
    #: not ours, and is neither reported running nor signalled
    starts: dict[str, str] = field(default_factory=dict)

    def running(self, name: str) -> bool:
        pid = self.pids.get(name)
        return pid is not None and pid != 0 and alive(pid) and process_identity(pid) == self.starts.get(name)

    @property
    def state_file(self) -> Path:
        return self.config.folder / "services.json"

    def save(self) -> None:
        from tiangou.paths import atomic_write

        with atomic_write(self.state_file) as tmp:
            tmp.write_text(json.dumps({"config": asdict(self.config), "pids": self.pids, "starts": self.starts},
                                      indent=2))

    @classmethod
    def load(cls, config: StackConfig) -> Stack:
        path = config.folder / "services.json"
        if not path.exists():
            return cls(config)
        data = json.loads(path.read_text())
        return cls(StackConfig(**data["config"]), {k: int(v) for k, v in data["pids"].items()},
                   dict(data.get("starts", {})))


# --- processes ---------------------------------------------------------------------------------------------


def alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, exited but not yet reaped, does not)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # a zombie (exited, not yet reaped by its parent) is not running
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def process_identity(pid: int) -> str | None:
    """``boot id:start time`` of process ``pid`` (None if it is gone): stable for a process's life, different for
    a later process that reuses the PID."""
    try:
        with open("/proc/sys/kernel/random/boot_id") as fh:
            boot = fh.read().strip()
        with open(f"/proc/{pid}/stat") as fh:
            start = fh.read().rsplit(")", 1)[1].split()[19]  # field 22: start time in clock ticks since boot
    except (OSError, IndexError):
        return None
    return f"{boot}:{start}"


def _bin(name: str) -> str:
    path = Path(sys.executable).parent / name
    return str(path) if path.exists() else name


def _start(name: str, cmd: list[str], env: dict[str, str], folder: Path) -> int:
    log = open(folder / f"{name}.log", "ab")  # noqa: SIM115 - the child keeps it
    log.write(f"\n--- {time.strftime('%Y-%m-%d %H:%M:%S')} {' '.join(cmd)}\n".encode())
    log.flush()
    proc = subprocess.Popen(cmd, env={**os.environ, **env}, stdout=log, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, cwd=PROJECT_ROOT, start_new_session=True)
    log.close()
    return proc.pid


def stop_pid(pid: int, timeout: float = 20.0) -> None:
    """SIGTERM the process group ``pid`` leads (we started it with a session of its own), then SIGKILL."""
    for sig, wait in ((signal.SIGTERM, timeout), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(pid, sig)
        except ProcessLookupError:
            return
        deadline = time.monotonic() + wait
        while time.monotonic() < deadline:
            try:
                os.waitpid(pid, os.WNOHANG)  # reap it if it is our child
            except ChildProcessError:
                pass
            if not _group_alive(pid):  # the leader and its children (a server's workers hold its port)
                return
            time.sleep(0.2)


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid:  # field 5 of /proc/PID/stat: the process group
            members.append(fields[0])
    return any(state != "Z" for state in members) if members else False


def _port_free(port: int) -> bool:
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as servers bind: old connections do not count
        try:
            s.bind((HOST, port))
        except OSError:
            return False
    return True


def _http_ok(url: str) -> bool:
    try:
        with urllib.request.urlopen(url, timeout=2) as resp:
            return resp.status == 200
    except Exception:
        return False


def _wait(name: str, ready: Any, pid: int, log: Path, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if ready():
            return
        if not alive(pid):
            tail = log.read_text(errors="replace")[-2000:] if log.exists() else ""
            raise ServiceError(f"{name} exited while starting (log {log}):\n{tail}")
        time.sleep(0.5)
    raise ServiceError(f"{name} did not answer within {timeout:.0f} s (log {log})")


# --- databases ---------------------------------------------------------------------------------------------


def ensure_database(server: str, name: str) -> None:
    """Create database ``name`` on PostgreSQL ``server`` if it does not exist."""
    import psycopg2

    try:
        conn = psycopg2.connect(f"{server.rstrip('/')}/postgres", connect_timeout=5)
    except psycopg2.OperationalError as exc:
        raise ServiceError(f"PostgreSQL at {server} is not reachable: {str(exc).strip()}") from None
    try:
        conn.autocommit = True
        with conn.cursor() as cur:
            cur.execute("SELECT 1 FROM pg_database WHERE datname = %s", (name,))
            if cur.fetchone() is None:
                cur.execute(f'CREATE DATABASE "{name}"')
    finally:
        conn.close()


def drop_database(server: str, name: str) -> None:
    import psycopg2

    conn = psycopg2.connect(f"{server.rstrip('/')}/postgres", connect_timeout=5)
    try:
        conn.autocommit = True
        with conn.cursor() as cur:
            cur.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
    finally:
        conn.close()


def postgres_reachable(server: str = DEFAULT_POSTGRES) -> str | None:
    """None when PostgreSQL answers at ``server``, else why not."""
    try:
        import psycopg2

        psycopg2.connect(f"{server.rstrip('/')}/postgres", connect_timeout=3).close()
        return None
    except Exception as exc:
        return f"PostgreSQL at {server} is not reachable ({str(exc).strip() or type(exc).__name__})"


# --- the services ------------------------------------------------------------------------------------------


def _commands(cfg: StackConfig) -> dict[str, tuple[list[str], dict[str, str], Any, float]]:
    """name -> (command, environment, readiness probe, start timeout [s])."""
    folder = cfg.folder
    pg = cfg.postgres.rstrip("/")
    mlflow = ([_bin("mlflow"), "server", "--host", HOST, "--port", str(cfg.mlflow_port), "--workers", "1",
               "--backend-store-uri", f"{pg.replace('postgresql://', 'postgresql+psycopg2://', 1)}/{cfg.mlflow_db}",
               "--artifacts-destination", str(folder / "mlartifacts"),
               "--allowed-hosts", f"{HOST}:{cfg.mlflow_port},localhost:{cfg.mlflow_port}"],
              {"MLFLOW_SERVER_ENABLE_JOB_EXECUTION": "false"},
              lambda: _http_ok(f"{cfg.mlflow_uri}/health"), 180.0)
    prefect_home = {"PREFECT_HOME": str(folder / "prefect-home"), "PREFECT_SERVER_ANALYTICS_ENABLED": "false"}
    prefect_server = ([_bin("prefect"), "server", "start", "--host", HOST, "--port", str(cfg.prefect_port)],
                      {**prefect_home, "PREFECT_API_DATABASE_CONNECTION_URL":
                       f"{pg.replace('postgresql://', 'postgresql+asyncpg://', 1)}/{cfg.prefect_db}",
                       "PREFECT_UI_ENABLED": "true"},
                      lambda: _http_ok(f"{cfg.prefect_api}/health"), 180.0)
    # the workers' state folder and record storage: the ones flows started with `tiangou services env` use
    state = Path(cfg.state) if cfg.state else state_dir()
    flow_env = {**cfg.env(), "TIANGOU_PROJECT": str(PROJECT_ROOT), "TIANGOU_HOME": str(state),
                "PREFECT_LOCAL_STORAGE_PATH": str(state / "prefect" / "storage"),
                "PREFECT_HOME": str(folder / "prefect-home")}
    worker = ([_bin("prefect"), "worker", "start", "--pool", cfg.work_pool, "--type", "process"], flow_env,
              _polling(folder / "prefect-worker.log"), 90.0)
    scheduler: tuple[list[str], dict[str, str], Callable[[], bool], float] = ([_bin("dask"), "scheduler", "--host", HOST, "--port", str(cfg.dask_port),
                  "--dashboard-address", f"{HOST}:{cfg.dask_dashboard_port}"], {},
                 lambda: not _port_free(cfg.dask_port), 60.0)
    workers = ([_bin("dask"), "worker", cfg.dask_address, "--host", HOST, "--nworkers", str(cfg.dask_workers),
                "--nthreads", "1", "--no-dashboard", "--local-directory", str(folder / "dask-worker-space"),
                "--preload", "tasks.import_times"],  # the record stale_modules reads, from the worker's start
               {**flow_env, "OMP_NUM_THREADS": "1"}, lambda: _dask_workers(cfg.dask_address) >= cfg.dask_workers,
               120.0)
    return {"mlflow": mlflow, "prefect-server": prefect_server, "prefect-worker": worker,
            "dask-scheduler": scheduler, "dask-workers": workers}


def _polling(log: Path) -> Any:
    """Ready once the worker's log says it polls its pool (it exits, and _wait reports it, if it cannot)."""
    size = log.stat().st_size if log.exists() else 0

    def ready() -> bool:
        if not log.exists():
            return False
        with open(log, "rb") as fh:
            fh.seek(size)
            text = fh.read().decode(errors="replace")
        return "started!" in text or "polling" in text.lower()

    return ready


def _dask_workers(address: str) -> int:
    try:
        from distributed import Client

        with Client(address, timeout=3) as c:
            return len(c.scheduler_info(n_workers=-1)["workers"])
    except Exception:
        return 0


def up(cfg: StackConfig, only: list[str] | None = None, echo: Any = print) -> Stack:
    """Start every service of the stack that is not running; return the stack with its PIDs."""
    names = only or list(SERVICES)
    unknown = set(names) - set(SERVICES)
    if unknown:
        raise ConfigError(f"unknown service(s) {sorted(unknown)} (known: {', '.join(SERVICES)})")
    cfg.state = cfg.state or str(state_dir())
    stack = Stack.load(cfg)
    live = [n for n in SERVICES if stack.running(n)]
    if live and asdict(stack.config) != asdict(cfg):
        raise ServiceError(f"the stack under {cfg.folder} already runs ({', '.join(live)}) with other settings "
                           f"({stack.config.env()}): `tiangou services down` first")
    stack.config = cfg
    ensure_database(cfg.postgres, cfg.mlflow_db)
    ensure_database(cfg.postgres, cfg.prefect_db)
    commands = _commands(cfg)
    ports = {"mlflow": cfg.mlflow_port, "prefect-server": cfg.prefect_port, "dask-scheduler": cfg.dask_port}
    for name in SERVICES:
        if name not in names:
            continue
        if stack.running(name):
            echo(f"{name}: running (pid {stack.pids[name]})")
            continue
        if name in ports and not _port_free(ports[name]):
            raise ServiceError(f"{name}: port {ports[name]} on {HOST} is taken by another process; choose another "
                               f"(--{name.split('-')[0]}-port) or stop it")
        cmd, env, ready, timeout = commands[name]
        pid = _start(name, cmd, env, cfg.folder)
        stack.pids[name], stack.starts[name] = pid, process_identity(pid) or ""
        stack.save()
        _wait(name, ready, pid, cfg.folder / f"{name}.log", timeout)
        echo(f"{name}: started (pid {pid}, log {cfg.folder / f'{name}.log'})")
    return stack


def down(cfg: StackConfig, only: list[str] | None = None, echo: Any = print) -> Stack:
    """Stop the services this stack started (workers first, servers last)."""
    stack = Stack.load(cfg)
    for name in reversed(SERVICES):
        if only and name not in only:
            continue
        ours = stack.running(name)
        pid = stack.pids.pop(name, None)
        stack.starts.pop(name, None)
        if pid and ours:
            stop_pid(pid)
            echo(f"{name}: stopped (pid {pid})")
        elif pid:
            echo(f"{name}: not running (pid {pid} is gone or now another process's; left alone)")
    stack.save()
    return stack


def status(cfg: StackConfig) -> dict[str, Any]:
    stack = Stack.load(cfg)
    return {name: {"pid": stack.pids.get(name), "running": stack.running(name)}
            for name in SERVICES} | {"env": stack.config.env()}


__all__ = ["SERVICES", "ServiceError", "Stack", "StackConfig", "down", "drop_database", "ensure_database",
           "postgres_reachable", "status", "stop_pid", "up"]
