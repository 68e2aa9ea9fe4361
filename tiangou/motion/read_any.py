"""Read any supported motion source into a MotionClip.

Formats: ``clip`` (a MotionClip parquet written by :meth:`MotionClip.save`), ``parquet`` / ``csv``
(a Go1 log, schema :mod:`tiangou.motion.go1_log`), ``lcm`` (an lcm-logger file of Go1 state),
``motion_imitation`` (JSON). ``format=None`` picks by suffix (and, for parquet, by whether the file
carries MotionClip metadata).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from tiangou.errors import DataError
from tiangou.motion.clip import MotionClip
from tiangou.motion.log_clip import log_to_clip

FORMATS = ("clip", "parquet", "csv", "lcm", "motion_imitation")


def detect_format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return "csv"
    if suffix == ".json":
        return "motion_imitation"
    if suffix in (".lcm", ".lcmlog", ".log") or path.name.startswith("lcmlog"):
        return "lcm"
    if suffix in (".parquet", ".pq"):
        try:
            meta = pq.read_schema(path).metadata or {}
        except (pa.ArrowInvalid, OSError) as exc:
            raise DataError(f"{path}: not a readable parquet file ({exc})") from None
        return "clip" if b"tiangou.clip" in meta else "parquet"
    raise DataError(f"{path}: cannot tell the format from the suffix {suffix!r}; pass format= one of {', '.join(FORMATS)}")


def read_log_frame(path: Path, fmt: str) -> pd.DataFrame:
    """A Go1 log frame from a parquet, CSV or LCM log file."""
    if fmt == "parquet":
        try:
            return pq.read_table(path).to_pandas()
        except (pa.ArrowInvalid, OSError) as exc:
            raise DataError(f"{path}: not a readable parquet file ({exc})") from None
    if fmt == "csv":
        try:
            return pd.read_csv(path)
        except pd.errors.EmptyDataError:
            raise DataError(f"{path}: empty file (no header, no rows)") from None
        except (pd.errors.ParserError, UnicodeDecodeError) as exc:
            raise DataError(f"{path}: not a readable CSV file ({exc})") from None
    if fmt == "lcm":
        from tiangou.motion.bridge_log import LEG_CONTROL, log_channels, read_bridge_log
        from tiangou.motion.lcm_log import read_lcm_log

        if LEG_CONTROL in log_channels(path):  # a robot bridge's leg_control_data + state_estimator_data
            return read_bridge_log(path)
        return read_lcm_log(path)
    raise DataError(f"{path}: {fmt!r} is not a Go1 log format")


def read_any(path: str | Path, format: str | None = None, robot: str = "go1", fps: float | None = None) -> MotionClip:
    """A MotionClip from ``path`` in ``format`` (default: detected); resampled to ``fps`` [Hz] if given."""
    path = Path(path)
    if not path.exists():
        raise DataError(f"{path}: file not found")
    if path.stat().st_size == 0:
        raise DataError(f"{path}: empty file")
    fmt = format or detect_format(path)
    if fmt not in FORMATS:
        raise DataError(f"{path}: unknown format {fmt!r} (known: {', '.join(FORMATS)})")
    if fmt == "clip":
        clip = MotionClip.load(path)
    elif fmt == "motion_imitation":
        from tiangou.motion.motion_imitation import read_motion_imitation

        clip = read_motion_imitation(path, robot=robot)
    else:
        clip = log_to_clip(read_log_frame(path, fmt), robot=robot, source=str(path))
        clip.meta["source_format"] = fmt
    if fps is not None:
        from tiangou.motion.resample import resample

        clip = resample(clip, fps)
    return clip
