"""The malformed-input corpus: every bad file raises a DataError whose message names file, field and row."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tiangou.errors import DataError
from tiangou.motion import read_any
from tiangou.motion.lcm_log import write_lcm_log


def _csv(df, tmp_path, name="bad.csv"):
    path = tmp_path / name
    df.to_csv(path, index=False)
    return path


def _mi(tmp_path, frames, **extra):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"LoopMode": "Wrap", "FrameDuration": 0.02, "Frames": frames, **extra}))
    return path


GOOD_FRAME = [0, 0, 0.28, 0, 0, 0, 1] + [0.0, 0.9, -1.8] * 4


CASES = {
    "missing column": (lambda df: df.drop(columns=["q_RL_calf"]), r"bad\.csv: missing column\(s\) q_RL_calf"),
    "nan": (lambda df: df.assign(q_FL_thigh=df.q_FL_thigh.where(df.index != 7, np.nan)), r"column 'q_FL_thigh' row 7: .*NaN"),
    "inf": (lambda df: df.assign(gyro_z=df.gyro_z.where(df.index != 3, np.inf)), r"column 'gyro_z' row 3: .*inf"),
    "duplicated timestamp": (lambda df: df.assign(t=df.t.where(df.index != 5, df.t[4])), r"column 't' row 5: duplicated timestamp"),
    "non-monotonic": (lambda df: df.assign(t=df.t.where(df.index != 9, df.t[9] - 0.5)), r"column 't' row 9: .*non-monotonic"),
    "non-unit quaternion": (lambda df: df.assign(imu_qw=df.imu_qw.where(df.index != 11, 2.0)), r"imu_qw.* row 11: quaternion norm"),
    "degrees": (lambda df: df.assign(q_FR_calf=np.degrees(df.q_FR_calf)), r"column 'q_FR_calf' row 0: .*degrees instead of radians"),
    "far outside limits": (lambda df: df.assign(q_RR_hip=df.q_RR_hip.where(df.index != 2, 2.5)), r"column 'q_RR_hip' row 2: joint angle 2.500"),
    "text in a number column": (lambda df: df.astype({"dq_FR_hip": object}).assign(dq_FR_hip=lambda d: d.dq_FR_hip.where(d.index != 4, "oops")),
                                r"column 'dq_FR_hip' row 4: 'oops' is not a number"),
    "single row": (lambda df: df.iloc[:1], r"1 sample\(s\)"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_csv(case, small_log, tmp_path):
    change, message = CASES[case]
    path = _csv(change(small_log.copy()), tmp_path)
    with pytest.raises(DataError, match=message) as err:
        read_any(path)
    assert str(path) in str(err.value)


def test_empty_file(tmp_path):
    path = tmp_path / "empty.csv"
    path.write_text("")
    with pytest.raises(DataError, match=r"empty\.csv: empty file"):
        read_any(path)


def test_header_only_csv(small_log, tmp_path):
    path = tmp_path / "header.csv"
    path.write_text(",".join(small_log.columns) + "\n")
    with pytest.raises(DataError, match=r"header\.csv: no rows"):
        read_any(path)


def test_truncated_parquet(small_log, tmp_path):
    path = tmp_path / "cut.parquet"
    small_log.to_parquet(path)
    path.write_bytes(path.read_bytes()[:500])
    with pytest.raises(DataError, match=r"cut\.parquet: not a readable parquet file"):
        read_any(path)


def test_corrupt_lcm(small_log, tmp_path):
    path = write_lcm_log(small_log, tmp_path / "state.lcm")
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 2: len(raw) // 2 + 40] = b"\xff" * 40
    path.write_bytes(bytes(raw))
    with pytest.raises(DataError, match=r"state\.lcm: event \d+"):
        read_any(path)


def test_truncated_lcm(small_log, tmp_path):
    path = write_lcm_log(small_log, tmp_path / "state.lcm")
    path.write_bytes(path.read_bytes()[:-37])
    with pytest.raises(DataError, match=r"state\.lcm: event \d+: corrupt or truncated"):
        read_any(path)


def test_lcm_not_a_log(tmp_path):
    path = tmp_path / "noise.lcm"
    path.write_bytes(b"this is not an lcm log at all" * 10)
    with pytest.raises(DataError, match=r"noise\.lcm"):
        read_any(path)


def test_mi_wrong_joint_count(tmp_path):
    path = _mi(tmp_path, [GOOD_FRAME, GOOD_FRAME[:-1]])
    with pytest.raises(DataError, match=r"bad\.json: field 'Frames' row 1: expected 19 values"):
        read_any(path)


def test_mi_missing_frame_duration(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"Frames": [GOOD_FRAME] * 3}))
    with pytest.raises(DataError, match=r"missing field 'FrameDuration'"):
        read_any(path)


def test_mi_truncated_json(tmp_path):
    path = _mi(tmp_path, [GOOD_FRAME] * 3)
    path.write_text(path.read_text()[:-20])
    with pytest.raises(DataError, match=r"bad\.json: not valid JSON"):
        read_any(path)


def test_mi_non_unit_quaternion(tmp_path):
    bad = list(GOOD_FRAME)
    bad[6] = 0.5
    path = _mi(tmp_path, [GOOD_FRAME, GOOD_FRAME, bad])
    with pytest.raises(DataError, match=r"Frames\[:, 3\].* row 2: quaternion norm 0.5"):
        read_any(path)


def test_mi_degrees(tmp_path):
    deg = GOOD_FRAME[:7] + list(np.degrees(GOOD_FRAME[7:]))
    path = _mi(tmp_path, [deg] * 3)
    with pytest.raises(DataError, match=r"Frames\[:, 8\]' row 0: .*degrees"):
        read_any(path)


def test_unknown_suffix(tmp_path):
    path = tmp_path / "x.bin"
    path.write_bytes(b"123")
    with pytest.raises(DataError, match=r"x\.bin: cannot tell the format"):
        read_any(path)
