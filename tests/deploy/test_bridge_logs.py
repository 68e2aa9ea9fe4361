"""Logs of the bridge's wire are sources: lcm-logger files of leg_control_data + state_estimator_data."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tiangou.errors import DataError
from tiangou.motion import go1_log as S
from tiangou.motion import read_any
from tiangou.motion.bridge_log import read_bridge_log, write_bridge_log
from tiangou.paths import data_dir


@pytest.mark.parametrize("with_position", [True, False])
def test_go1_log_through_the_bridge_format(tmp_path, with_position):
    df = pd.read_parquet(data_dir() / "sample_go1_log.parquet").iloc[:300]
    path = write_bridge_log(df, tmp_path / "go1.lcm", with_position=with_position)
    back = read_bridge_log(path)
    assert len(back) == len(df)
    assert np.allclose(back[S.Q].to_numpy(), df[S.Q].to_numpy(), atol=1e-6)  # float32 on the wire
    assert np.allclose(back["t"].to_numpy(), df["t"].to_numpy(), atol=1e-6)
    assert (S.BASE_POS[0] in back.columns) == with_position
    clip = read_any(path, robot="go1")  # detected as a bridge log by its channels
    assert clip.robot == "go1" and len(clip) == len(df)
    assert clip.meta["source_format"] == "lcm"
    if not with_position:
        assert clip.meta["base_position"] == "leg odometry"


def test_simulated_robot_records_an_ingestible_log(tmp_path, deploy_cfg):
    from tests.deploy.conftest import KEY
    from tiangou.deploy.lockstep import Lockstep

    ls = Lockstep(deploy_cfg, KEY)
    path = tmp_path / "tiangou.lcm"
    ls.sim.record(str(path))
    try:
        ls.run(1.0)
    finally:
        ls.close()
    clip = read_any(path, robot="tiangou")
    assert clip.robot == "tiangou" and 450 <= len(clip) <= 500
    assert abs(clip.dt - 0.002) < 1e-6
    assert np.max(np.abs(clip.q[-1] - ls.sim.worlds.q[0])) < 0.05


def test_not_a_bridge_log_is_named(tmp_path):
    import lcm

    path = tmp_path / "other.lcm"
    log = lcm.EventLog(str(path), "w", overwrite=True)
    log.write_event(0, "SOMETHING", b"abc")
    log.close()
    with pytest.raises(DataError, match="not a bridge log"):
        read_bridge_log(path)
