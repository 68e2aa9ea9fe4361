"""The CLI's local Prefect server: started by the first flow command, reused by the next, every flow run recorded
in it, stopped by its supervisor once no command has held it for the idle time."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import urllib.request


def _cli(env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "flows.cli", *args], capture_output=True, text=True, env=env,
                          timeout=600)


def _alive(pid: int) -> bool:
    from flows.local_server import _alive as alive

    return alive(pid)


def test_commands_share_one_local_server_that_stops_when_idle(tmp_path):
    home = tmp_path / "state"
    env = {**os.environ, "TIANGOU_HOME": str(home), "PREFECT_HOME": str(home / "prefect"),
           "MLFLOW_TRACKING_URI": f"sqlite:///{home / 'mlflow.db'}", "TIANGOU_PREFECT_SERVER_IDLE_S": "20"}
    env.pop("PREFECT_API_URL", None)
    env.pop("TIANGOU_PREFECT_SERVER", None)
    state_file = home / "prefect" / "local-server" / "state.json"
    first = _cli(env, "robots", "--set", "robots.cards=[go1]")
    assert first.returncode == 0, first.stderr[-3000:]
    state = json.loads(state_file.read_text())
    second = _cli(env, "robots", "--set", "robots.cards=[go1]")
    assert second.returncode == 0, second.stderr[-3000:]
    again = json.loads(state_file.read_text())
    try:
        assert again["url"] == state["url"] and again["server"] == state["server"]  # reused, not restarted
        assert not (home / "prefect" / "local-server" / "leases" / str(os.getpid())).exists()
        # both commands' flow runs are in the server's database, completed
        req = urllib.request.Request(f"{state['url']}/flow_runs/filter", data=b"{}", method="POST",
                                     headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=30) as resp:
            runs = json.loads(resp.read())
        assert sum(1 for r in runs if r["state_type"] == "COMPLETED") >= 2
        status = _cli(env, "prefect-server", "status")
        assert status.returncode == 0 and state["url"] in status.stdout.replace("\n", "")
    finally:
        deadline = time.monotonic() + 120  # no lease is left: the supervisor stops the server after 20 s idle
        while _alive(state["supervisor"]) and time.monotonic() < deadline:
            time.sleep(0.5)
    assert not _alive(state["supervisor"]) and not _alive(state["server"])
    assert not state_file.exists()
    assert "no local Prefect server runs" in _cli(env, "prefect-server", "status").stdout


def test_a_server_that_misses_its_start_limit_is_a_clear_error(tmp_path):
    """TIANGOU_PREFECT_SERVER_START_S sets how long the supervisor waits for the server to answer; past it the
    command fails without a traceback, and the server's log names the limit and the variable."""
    home = tmp_path / "state"
    env = {**os.environ, "TIANGOU_HOME": str(home), "PREFECT_HOME": str(home / "prefect"),
           "MLFLOW_TRACKING_URI": f"sqlite:///{home / 'mlflow.db'}", "TIANGOU_PREFECT_SERVER_START_S": "0.01"}
    env.pop("PREFECT_API_URL", None)
    env.pop("TIANGOU_PREFECT_SERVER", None)
    res = _cli(env, "robots", "--set", "robots.cards=[go1]")
    assert res.returncode != 0 and "Traceback" not in res.stderr, res.stderr[-3000:]
    assert "local Prefect server did not start" in res.stdout + res.stderr
    log = (home / "prefect" / "local-server" / "server.log").read_text()
    assert "did not answer in 0.01 s" in log and "TIANGOU_PREFECT_SERVER_START_S" in log
