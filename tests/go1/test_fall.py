"""A fall of the simulated Go1 is a platform error: a clear message (gait, time, height), no traceback.

``gaits.mpc.fz_max=20`` (20 N per foot for a 12 kg robot) cannot hold the Go1 up: it sinks below
the 0.12 m fall height about 0.1 s into the Trot.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys

import pandas as pd
import pytest

from tiangou.config import load_config
from tiangou.errors import Fell, TiangouError
from tiangou.go1 import simulate_go1

FALLS = ["gaits.mpc.fz_max=20.0", "gaits.start_stand_s=0.5"]


@pytest.fixture(scope="module")
def fall() -> Fell:
    with pytest.raises(Fell) as err:
        simulate_go1(["Trot"], 1.0, load_config(None, FALLS).gaits)
    return err.value


def test_fall_names_gait_time_and_height_and_carries_the_partial_log(fall):
    assert isinstance(fall, TiangouError)
    assert fall.gait == "Trot" and 0.5 < fall.t < 1.0 and fall.height < 0.12
    message = str(fall)
    assert message.startswith(f"the simulated Go1 fell in gait 'Trot' at t={fall.t:.2f} s, base height ")
    assert "base below 0.12 m" in message and "--set gaits." in message
    assert isinstance(fall.log, pd.DataFrame) and fall.log.attrs["fell_at"] == fall.t
    assert fall.args == (message, fall.log)  # callers that read exc.args[1] get the partial log
    assert float(fall.log["t"].iloc[-1]) == pytest.approx(fall.t)


def test_fall_survives_pickling(fall):
    """Prefect and Dask ship a task's exception between processes."""
    back = pickle.loads(pickle.dumps(fall))
    assert type(back) is Fell and str(back) == str(fall)
    assert (back.gait, back.t, back.height) == (fall.gait, fall.t, fall.height)
    pd.testing.assert_frame_equal(back.log, fall.log)


def _cli(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "COLUMNS": "400", "PREFECT_SERVER_EPHEMERAL_STARTUP_TIMEOUT_SECONDS": "180"}
    return subprocess.run([sys.executable, "-m", "flows.cli", *args], capture_output=True, text=True, env=env,
                          timeout=600)


def test_cli_source_stage_fall_exits_2_with_the_message_and_no_traceback():
    sets = [*FALLS, "transfer.train_gaits=[Trot]", "retarget.ablation.gaits=[Trot]"]
    out = _cli("run", "transfer", "--preset", "quick", *[a for s in sets for a in ("--set", s)])
    assert out.returncode == 2, out.stdout[-3000:] + out.stderr[-3000:]
    assert "error: the simulated Go1 fell in gait 'Trot' at t=" in out.stderr
    assert "Traceback" not in out.stdout + out.stderr


def test_cli_go1_simulate_keeps_the_partial_log_of_a_fall(tmp_path):
    log = tmp_path / "fell.parquet"
    out = _cli("go1", "simulate", "--out", str(log), "--gaits", "Trot", "--seconds", "1.0",
               *[a for s in FALLS for a in ("--set", s)])
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "the simulated Go1 fell in gait 'Trot'" in out.stdout and "the partial log is written" in out.stdout
    assert log.exists() and "Traceback" not in out.stdout + out.stderr
