"""The embedded default's Prefect server: started once by the CLI, reused by every command, stopped when idle.

Prefect's ephemeral mode starts a server subprocess for every command that runs a flow and polls it
every 0.1 s until it answers (about 6 s per command on a loaded 2-core machine, before any work).
Instead, the first CLI command that runs a flow starts ``prefect server start`` on 127.0.0.1 (a free
port, the database in ``PREFECT_HOME`` as the ephemeral server's, no UI) under a small supervisor
process, and later commands point ``PREFECT_API_URL`` at it: one HTTP health check, no start-up.

- **Leases.** Each command that uses the server leaves ``<PREFECT_HOME>/local-server/leases/<pid>``
  while it runs. The supervisor stops the server when no leasing process is alive and the last one
  ended ``TIANGOU_PREFECT_SERVER_IDLE_S`` seconds ago (600 by default), so nothing outlives its use
  by long; a long flow keeps it up for as long as it runs, whatever the idle time.
- **Start-up limit.** The supervisor gives the server ``TIANGOU_PREFECT_SERVER_START_S`` seconds (180 by
  default) to answer; a heavily loaded machine may need more.
- **One per home.** The supervisor holds ``supervisor.lock`` (``flock``) for its lifetime, and clients
  take ``start.lock`` around "is one up, else start one", so two commands started at once share one
  server. The supervisor reports "ready" through a pipe: the client blocks on it, no polling.
- **Opting out.** ``TIANGOU_PREFECT_SERVER=ephemeral`` keeps Prefect's ephemeral mode; a
  ``PREFECT_API_URL`` already set (a real server, the service stack) is always used as it is.

``tiangou prefect-server status|stop`` shows and stops it; ``state.json`` holds its URL and PIDs.
"""

from __future__ import annotations

import atexit
import fcntl
import json
import os
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from typing import Any

from tasks.services import alive as _alive
from tiangou.errors import LocalServerError

IDLE_ENV = "TIANGOU_PREFECT_SERVER_IDLE_S"
MODE_ENV = "TIANGOU_PREFECT_SERVER"
DEFAULT_IDLE_S = 600.0
START_ENV = "TIANGOU_PREFECT_SERVER_START_S"
START_TIMEOUT_S = 180.0  #: the default of START_ENV


def folder() -> Path:
    """``<PREFECT_HOME>/local-server``: the state file, the locks, the leases and the log."""
    home = Path(os.environ.get("PREFECT_HOME") or Path.home() / ".prefect")
    path = home / "local-server"
    (path / "leases").mkdir(parents=True, exist_ok=True)
    return path


def _prefect_version() -> str:
    from importlib.metadata import version

    return version("prefect")


def healthy(url: str, timeout: float = 2.0) -> bool:
    """Whether the Prefect API at ``url`` (``…/api``) answers its health check."""
    try:
        with urllib.request.urlopen(f"{url}/health", timeout=timeout) as resp:
            return resp.status == 200
    except OSError:
        return False


def read_state() -> dict[str, Any] | None:
    try:
        return json.loads((folder() / "state.json").read_text())
    except (OSError, ValueError):
        return None


def _usable(state: dict[str, Any] | None) -> bool:
    """A server of this Prefect and this Python that answers."""
    return state is not None and bool(state) and state.get("prefect") == _prefect_version() and state.get("python") == sys.executable \
        and _alive(int(state.get("supervisor", 0) or 0)) and healthy(state["url"])


def _lease() -> None:
    path = folder() / "leases" / str(os.getpid())
    path.write_text(str(os.getpid()))

    def release() -> None:
        try:
            path.unlink()
        except OSError:
            pass

    atexit.register(release)


def use_local_server() -> str | None:
    """Point this process's Prefect at the local server, starting it if none is up; its API URL, or None when
    ``PREFECT_API_URL`` is set already or ``TIANGOU_PREFECT_SERVER=ephemeral`` (module docstring).

    Must run before Prefect is imported: Prefect reads its settings once, at import."""
    if os.environ.get("PREFECT_API_URL") or os.environ.get(MODE_ENV, "local") == "ephemeral":
        return None
    if os.environ.get(MODE_ENV, "local") != "local":
        raise LocalServerError(f"{MODE_ENV}={os.environ[MODE_ENV]!r}: expected 'local' or 'ephemeral'")
    _lease()  # before the check: a supervisor about to stop for idleness sees this process first
    state = read_state()
    if not _usable(state):
        with open(folder() / "start.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            state = read_state()
            if not _usable(state):
                if state and _alive(int(state.get("supervisor", 0) or 0)):
                    if state.get("prefect") == _prefect_version() and state.get("python") == sys.executable:
                        # it runs but does not answer here (another network namespace, or it is hung):
                        # leave it be, and use Prefect's ephemeral mode in this process
                        return None
                    stop_local_server()  # another Prefect or Python: replace it
                state = _start()
    assert state is not None  # usable, or just started
    os.environ["PREFECT_API_URL"] = state["url"]
    return state["url"]


def _start() -> dict[str, Any]:
    """Start a supervisor and wait for its "ready" line on a pipe; the state it wrote."""
    log = folder() / "server.log"
    read_end, write_end = os.pipe()
    env = {k: v for k, v in os.environ.items() if k != "PREFECT_API_URL"}
    with open(log, "ab") as out:
        proc = subprocess.Popen([sys.executable, "-m", "flows.local_server", "--ready-fd", str(write_end)],
                                pass_fds=(write_end,), stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
                                start_new_session=True, env=env, cwd=str(Path(__file__).resolve().parents[1]))
    os.close(write_end)
    with os.fdopen(read_end) as ready:
        line = ready.readline().strip()  # blocks until the supervisor says ready, or exits (EOF)
    state = read_state()
    if line != "ready" or not state:
        code = proc.poll()
        raise LocalServerError(f"the local Prefect server did not start ({line or f'supervisor exited {code}'}); "
                               f"see {log}, or run with {MODE_ENV}=ephemeral")
    return state


def stop_local_server(timeout: float = 30.0) -> bool:
    """Stop the local server of this ``PREFECT_HOME`` (SIGTERM to its supervisor); whether one was running."""
    state = read_state()
    pid = int((state or {}).get("supervisor", 0) or 0)
    if not pid or not _alive(pid):
        return False
    os.kill(pid, signal.SIGTERM)
    deadline = time.monotonic() + timeout
    with open(folder() / "supervisor.lock", "w") as lock:  # the supervisor holds it until it has stopped the server
        while True:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                return True
            except BlockingIOError:
                if time.monotonic() > deadline:
                    raise LocalServerError(f"the local Prefect server's supervisor (pid {pid}) did not stop") from None
                time.sleep(0.05)


# --- the supervisor (python -m flows.local_server) ----------------------------------------------------------


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _live_leases() -> int:
    n = 0
    for path in (folder() / "leases").iterdir():
        try:
            pid = int(path.name)
        except ValueError:
            continue
        if _alive(pid):
            n += 1
        else:
            path.unlink(missing_ok=True)
    return n


def supervise(ready_fd: int | None) -> int:
    """Run ``prefect server start`` until it has been idle for the idle time (module docstring)."""
    lock = open(folder() / "supervisor.lock", "w")
    fcntl.flock(lock, fcntl.LOCK_EX)  # a supervisor stopping for idleness holds it until its server is down
    idle_s = float(os.environ.get(IDLE_ENV, DEFAULT_IDLE_S))
    port = _free_port()
    url = f"http://127.0.0.1:{port}/api"
    env = {**os.environ, "PREFECT_SERVER_UI_ENABLED": "false", "PREFECT_UI_ENABLED": "false",
           "PREFECT_SERVER_ANALYTICS_ENABLED": "false"}
    server = subprocess.Popen([sys.executable, "-m", "prefect", "server", "start", "--host", "127.0.0.1", "--port",
                               str(port), "--analytics-off", "--log-level", "WARNING"], env=env,
                              stdin=subprocess.DEVNULL)
    stopping = {"now": False}

    def on_term(_sig: int, _frame: Any) -> None:
        stopping["now"] = True

    signal.signal(signal.SIGTERM, on_term)
    signal.signal(signal.SIGINT, on_term)
    state_file = folder() / "state.json"
    try:
        # the server answers once its database is migrated and its services started; this runs once per
        # server, not per command (a short backoff, not a fixed period)
        start_s = float(os.environ.get(START_ENV, START_TIMEOUT_S))
        wait, deadline = 0.02, time.monotonic() + start_s
        while not healthy(url, timeout=1.0):
            if server.poll() is not None or stopping["now"] or time.monotonic() > deadline:
                print(f"prefect server exited ({server.poll()}) or did not answer in {start_s:g} s (more: "
                      f"{START_ENV})", flush=True)
                return 1
            time.sleep(wait)
            wait = min(wait * 1.5, 0.25)
        state = {"url": url, "port": port, "server": server.pid, "supervisor": os.getpid(),
                 "prefect": _prefect_version(), "python": sys.executable, "idle_s": idle_s,
                 "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        part = state_file.with_suffix(f".{os.getpid()}.part")
        part.write_text(json.dumps(state, indent=1))
        part.replace(state_file)
        print(f"prefect server at {url} (pid {server.pid})", flush=True)
        if ready_fd is not None:
            os.write(ready_fd, b"ready\n")
            os.close(ready_fd)
            ready_fd = None
        last_use = time.monotonic()
        while not stopping["now"] and server.poll() is None:
            if _live_leases():
                last_use = time.monotonic()
            elif time.monotonic() - last_use > idle_s:
                print(f"idle for {idle_s:g} s: stopping", flush=True)
                break
            time.sleep(1.0)
        return 0
    finally:
        try:
            if (mine := read_state()) and mine.get("supervisor") == os.getpid():
                state_file.unlink(missing_ok=True)
        finally:
            if server.poll() is None:
                server.terminate()
                try:
                    server.wait(20)
                except subprocess.TimeoutExpired:
                    server.kill()
                    server.wait()
            if ready_fd is not None:
                os.close(ready_fd)
            fcntl.flock(lock, fcntl.LOCK_UN)
            lock.close()


def main() -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ready-fd", type=int, default=None)
    return supervise(ap.parse_args().ready_fd)


if __name__ == "__main__":
    sys.exit(main())
