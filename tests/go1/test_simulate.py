"""The simulated Go1 at short durations: it walks, tracks its commands and keeps its gait's schedule.

Figures at full length (8 s per gait) are measured by ``bench/bench_go1_mpc.py``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tiangou.config import load_config
from tiangou.go1 import simulate_go1
from tiangou.motion import go1_log as S
from tiangou.motion import log_to_clip
from tiangou.motion.gait_stats import gait_schedules, phase_error
from tiangou.paths import data_dir
from tiangou.transforms import rpy_of


def _heading_speed_and_yaw_rate(df: pd.DataFrame) -> tuple[float, float]:
    """Mean forward speed [m/s] in the heading frame and mean yaw rate [rad/s] over the second half."""
    part = df.iloc[len(df) // 2:]
    yaw = rpy_of(part[["imu_qx", "imu_qy", "imu_qz", "imu_qw"]].to_numpy())[:, 2]
    vf = part["base_vx"] * np.cos(yaw) + part["base_vy"] * np.sin(yaw)
    return float(vf.mean()), float(part["gyro_z"].mean())


@pytest.fixture(scope="module")
def short_run() -> pd.DataFrame:
    cfg = load_config(overrides=["gaits.start_stand_s=0.3"]).gaits
    return simulate_go1(["Trot", "Turn Left", "Backward Trot"], seconds=3.0, config=cfg)


def test_log_schema_and_no_fall(short_run):
    df = short_run
    assert list(df.columns) == S.ALL
    assert df["t"].is_monotonic_increasing and abs(np.median(np.diff(df["t"])) - 0.01) < 1e-9
    rpy = rpy_of(df[["imu_qx", "imu_qy", "imu_qz", "imu_qw"]].to_numpy())
    assert df["base_z"].min() > 0.15
    assert np.abs(rpy[:, :2]).max() < 0.5
    assert df.attrs["mpc_failures"] == 0 and len(df.attrs["mpc_solve_s"]) > 100
    # a still IMU reads gravity as +z specific force
    assert 9.0 < df.loc[df.gait == "Stand", "acc_z"].mean() < 10.6


def test_tracks_commands(short_run):
    for gait in ("Trot", "Backward Trot"):
        part = short_run[short_run.gait == gait]
        v, _ = _heading_speed_and_yaw_rate(part)
        cmd = part["cmd_vx"].iloc[-1]
        assert abs(v - cmd) < 0.25 * abs(cmd), (gait, v, cmd)
    part = short_run[short_run.gait == "Turn Left"]
    _, w = _heading_speed_and_yaw_rate(part)
    assert abs(w - 0.9) < 0.3 * 0.9, w


def test_log_to_clip_feet_on_the_ground(short_run):
    clip = log_to_clip(short_run)
    stance_z = clip.foot_pos[..., 2][clip.contacts]
    assert np.abs(stance_z - 0.02).max() < 0.015  # foot centres a radius above the floor in stance
    assert clip.robot == "go1" and clip.gaits == ["Stand", "Trot", "Turn Left", "Backward Trot"]


def test_sample_log_schedules_match_definitions():
    """The shipped sample (1.5 s per gait, all 8 gaits): duty within 0.1, phases within 0.1 cycle."""
    cfg = load_config().gaits
    clip = log_to_clip(pd.read_parquet(data_dir() / "sample_go1_log.parquet"))
    assert set(cfg.sequence) <= set(clip.gaits)
    stats = gait_schedules(clip, skip=0.5)
    for name in cfg.sequence:
        spec, got = cfg.gaits[name], stats[name]
        assert np.abs(np.array(got["duty"]) - spec.duty).max() < 0.1, (name, got)
        if spec.duty < 1.0:
            planned = [(o - spec.offsets[0]) % 1.0 for o in spec.offsets]
            errs = [phase_error(m, p) for m, p in zip(got["offsets"], planned, strict=True)]
            assert max(errs) < 0.1, (name, got, planned)


def test_long_stand_holds_height_and_footprint():
    """A 3.5 s stand: the torque-controlled stance feet must not splay apart and the base must not sink
    (without the stance hold the feet slid outward from about 2 s and the base dropped ~5 cm)."""
    cfg = load_config(overrides=["gaits.start_stand_s=0.5"]).gaits
    df = simulate_go1(["Stand"], seconds=3.0, config=cfg)
    late = df[df["t"] > 1.0]
    feet_y = late[[f"foot_{leg}_y" for leg in ("FR", "FL", "RR", "RL")]].to_numpy()
    assert np.abs(feet_y - feet_y[0]).max() < 0.01
    height = cfg.mpc.body_height
    assert np.abs(late["base_z"] - height).max() < 0.01, late["base_z"].describe()
    rpy = rpy_of(late[["imu_qx", "imu_qy", "imu_qz", "imu_qw"]].to_numpy())
    assert np.abs(rpy[:, :2]).max() < 0.03
