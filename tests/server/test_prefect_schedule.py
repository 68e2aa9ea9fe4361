"""A real Prefect server takes a cron deployment from `tiangou serve`, and a triggered run completes."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from tests.server.conftest import BIN, stop
from tiangou.paths import PROJECT_ROOT

pytestmark = pytest.mark.server

CHECK = textwrap.dedent('''
    import asyncio, sys, time
    from prefect.client.orchestration import get_client
    from prefect.deployments import run_deployment

    async def wait_deployment():
        async with get_client() as c:
            for _ in range(240):
                try:
                    d = await c.read_deployment_by_name("ablation/ablation-nightly")
                    return d
                except Exception:
                    await asyncio.sleep(0.5)
        raise SystemExit("deployment never appeared")

    d = asyncio.run(wait_deployment())
    crons = [s.schedule.cron for s in d.schedules]
    print("CRON", crons)
    run = run_deployment("ablation/ablation-nightly", timeout=240)
    print("STATE", run.state.type.value)
''')


def test_cron_deployment_served_and_run(prefect_server, tmp_path):
    env = dict(os.environ, PREFECT_API_URL=prefect_server)
    sample = PROJECT_ROOT / "data" / "sample_go1_log.parquet"
    serve = subprocess.Popen([str(BIN / "tiangou"), "serve", "ablation", "--cron", "0 4 * * *", "--name", "ablation-nightly",
                              "--set", f"retarget.ablation.source={sample}", "--set", "retarget.ablation.gaits=[Trot]",
                              "--set", "retarget.ablation.variants=[ik, car]"], env=env, stdout=open(tmp_path / "serve.log", "w"),
                             stderr=subprocess.STDOUT)
    try:
        out = subprocess.run([sys.executable, "-c", CHECK], env=env, capture_output=True, text=True, timeout=400)
        assert out.returncode == 0, out.stderr[-3000:] + (tmp_path / "serve.log").read_text()[-3000:]
        assert "CRON ['0 4 * * *']" in out.stdout
        assert "STATE COMPLETED" in out.stdout, out.stdout + (tmp_path / "serve.log").read_text()[-3000:]
    finally:
        stop(serve)


def test_serve_refuses_without_a_server():
    env = dict(os.environ)
    env.pop("PREFECT_API_URL", None)
    out = subprocess.run([str(BIN / "tiangou"), "serve", "robots", "--cron", "0 4 * * *"], env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 2
    assert "schedules need a real Prefect server" in out.stderr
