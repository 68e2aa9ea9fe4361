"""A round trip per format: what is written is read back (within the format's precision)."""

from __future__ import annotations

import numpy as np

from tiangou.motion import MotionClip, log_to_clip, read_any, resample
from tiangou.motion import go1_log as S
from tiangou.motion.lcm_log import read_lcm_log, write_lcm_log
from tiangou.motion.motion_imitation import FL_FIRST, write_motion_imitation


def test_parquet_log_roundtrip(small_log, tmp_path):
    path = tmp_path / "log.parquet"
    small_log.to_parquet(path)
    clip = read_any(path)
    ref = log_to_clip(small_log)
    assert np.allclose(clip.q, ref.q) and np.allclose(clip.foot_pos, ref.foot_pos)
    assert clip.meta["base_position"] == "ground truth"
    assert np.array_equal(clip.contacts, small_log[S.CONTACT].to_numpy(bool))
    # IMU (w, x, y, z) became the clip's (x, y, z, w)
    assert np.allclose(clip.root_quat[:, 3], small_log["imu_qw"])


def test_csv_log_roundtrip(small_log, tmp_path):
    path = tmp_path / "log.csv"
    small_log.to_csv(path, index=False)
    clip = read_any(path)
    assert np.allclose(clip.q, small_log[S.Q].to_numpy(), atol=1e-9)
    assert list(clip.gaits) == list(dict.fromkeys(small_log["gait"]))


def test_lcm_roundtrip_and_leg_odometry(small_log, tmp_path):
    path = write_lcm_log(small_log, tmp_path / "state.lcm")
    back = read_lcm_log(path)
    assert np.allclose(back[S.Q].to_numpy(), small_log[S.Q].to_numpy(), atol=1e-6)  # float32 on the wire
    assert np.allclose(back["t"], small_log["t"], atol=1e-6)
    clip = read_any(path)
    assert clip.meta["base_position"] == "leg odometry"
    # odometry from the stance feet follows the true base within a few centimetres over 2 s
    truth = small_log[S.BASE_POS].to_numpy()
    err = np.linalg.norm((clip.root_pos - clip.root_pos[0]) - (truth - truth[0]), axis=1)
    assert err.max() < 0.08, err.max()


def test_motion_imitation_roundtrip_both_leg_orders(small_log, tmp_path):
    clip = log_to_clip(small_log)
    for order in ("FR", "FL"):
        path = write_motion_imitation(clip, tmp_path / f"m_{order}.json", leg_order=order)
        back = read_any(path) if order == "FR" else __import__("tiangou.motion.motion_imitation", fromlist=["x"]).read_motion_imitation(path, leg_order="FL")
        assert np.allclose(back.q, clip.q, atol=1e-6)
        assert np.allclose(back.root_pos, clip.root_pos, atol=1e-6)
        assert np.allclose(back.foot_pos, clip.foot_pos, atol=2e-3)
    assert np.array_equal(FL_FIRST[FL_FIRST], np.arange(12))


def test_clip_parquet_roundtrip(small_log, tmp_path):
    clip = log_to_clip(small_log)
    back = read_any(clip.save(tmp_path / "clip.parquet"))
    assert np.allclose(back.q, clip.q) and back.meta["base_position"] == "ground truth"


def test_resample_halves_rate(small_log):
    clip = log_to_clip(small_log)
    half = resample(clip, clip.fps / 2)
    assert abs(half.fps - clip.fps / 2) < 1e-6
    assert np.allclose(half.q[1], clip.q[2], atol=1e-9)
    assert np.allclose(np.linalg.norm(half.root_quat, axis=1), 1.0)
    assert isinstance(half, MotionClip)


def test_select_gait_takes_the_longest_run_not_a_settling_stand():
    import numpy as np

    from tiangou.motion.clip import MotionClip

    n = 30
    gait = np.array(["Stand"] * 5 + ["Trot"] * 10 + ["Stand"] * 15, dtype=object)  # settle, Trot, the Stand segment
    clip = MotionClip(np.arange(n) * 0.01, np.zeros((n, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)), np.zeros((n, 12)),
                      np.zeros((n, 4, 3)), np.zeros((n, 4), dtype=bool), gait, "go1", {})
    stand = clip.select_gait("Stand")
    assert len(stand) == 15 and stand.t[0] == 0.15
    assert len(clip.select_gait("Trot")) == 10
