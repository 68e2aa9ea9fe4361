"""Source clips for retargeting: MotionClip parquet files, Go1 logs and motion_imitation JSON motions.

motion_imitation (and GenLoco) store a motion as JSON: ``FrameDuration`` [s] and ``Frames``, each
frame ``[root x, y, z, root quaternion x, y, z, w, 12 joint angles]``; the reader is
:func:`tiangou.motion.motion_imitation.read_motion_imitation` (feet from the source robot's FK,
contacts estimated from foot height and speed, since the format carries neither).
"""

from __future__ import annotations

from pathlib import Path

from tiangou.errors import DataError
from tiangou.motion.clip import MotionClip
from tiangou.motion.motion_imitation import read_motion_imitation as _read_mi
from tiangou.robots.spec import RobotSpec


def read_motion_imitation(path: str | Path, spec: RobotSpec, gait: str | None = None) -> MotionClip:
    """A MotionClip of ``spec`` from a motion_imitation JSON file; errors name the file, field and row."""
    return _read_mi(path, robot=str(spec.source), gait=gait)


def load_source(path: str | Path, spec: RobotSpec) -> MotionClip:
    """A source clip from ``path``: motion_imitation ``.json``, a MotionClip ``.parquet``, a Go1 log
    (parquet/CSV/LCM in the platform's schema, through :func:`tiangou.motion.read_any`)."""
    from tiangou.motion import read_any

    path = Path(path)
    if path.suffix == ".json":
        return read_motion_imitation(path, spec)
    if path.suffix == ".parquet":
        try:
            return MotionClip.load(path)
        except DataError as exc:
            if "not a MotionClip file" not in str(exc):
                raise
    return read_any(path, robot=spec.name)
