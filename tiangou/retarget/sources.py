"""Source clips for retargeting: MotionClip parquet files and motion_imitation JSON motions.

motion_imitation (and GenLoco) store a motion as JSON: ``FrameDuration`` [s] and ``Frames``, each
frame ``[root x, y, z, root quaternion x, y, z, w, 12 joint angles]`` with joints in the order
FR, FL, RR, RL × (hip, upper, lower) — the platform's order — and the quaternion in PyBullet's
(x, y, z, w). Feet come from the source robot's FK and contacts from the foot height (foot-sphere
bottom within ``contact_height`` of the ground), since the format carries neither.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from tiangou.errors import DataError
from tiangou.motion.clip import MotionClip
from tiangou.robots.kinematics import Kinematics
from tiangou.robots.spec import RobotSpec


def read_motion_imitation(path: str | Path, spec: RobotSpec, gait: str | None = None,
                          contact_height: float = 0.01) -> MotionClip:
    """A MotionClip of ``spec`` from a motion_imitation JSON file; errors name the file, field and row."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise DataError(f"{path}: file not found") from None
    except json.JSONDecodeError as exc:
        raise DataError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(data, dict) or "Frames" not in data or "FrameDuration" not in data:
        raise DataError(f"{path}: expected a motion_imitation motion with 'FrameDuration' and 'Frames'")
    dt = data["FrameDuration"]
    if not isinstance(dt, int | float) or dt <= 0:
        raise DataError(f"{path}: FrameDuration: expected a positive number of seconds, got {dt!r}")
    frames = data["Frames"]
    if not isinstance(frames, list) or len(frames) < 2:
        raise DataError(f"{path}: Frames: expected a list of at least 2 frames")
    for i, f in enumerate(frames):
        if not isinstance(f, list) or len(f) != 19:
            raise DataError(f"{path}: Frames row {i}: expected 19 numbers (pos 3, quat 4, joints 12), "
                            f"got {len(f) if isinstance(f, list) else type(f).__name__}")
    arr = np.asarray(frames, dtype=float)
    if not np.isfinite(arr).all():
        row = int(np.flatnonzero(~np.isfinite(arr).all(axis=1))[0])
        raise DataError(f"{path}: Frames row {row}: not a finite number")
    n = arr.shape[0]
    quat = arr[:, 3:7] / np.linalg.norm(arr[:, 3:7], axis=1, keepdims=True)
    q = arr[:, 7:]
    feet = Kinematics(spec).foot_positions(q, arr[:, :3], quat)
    contacts = feet[..., 2] - spec.foot_radius < contact_height
    label = gait or path.stem
    return MotionClip(np.arange(n) * float(dt), arr[:, :3], quat, q, feet, contacts, np.full(n, label, dtype=object),
                      spec.name, {"source_file": str(path), "format": "motion_imitation"})


def load_source(path: str | Path, spec: RobotSpec) -> MotionClip:
    """A source clip from ``path``: motion_imitation ``.json`` or a MotionClip ``.parquet`` (other
    formats through :func:`tiangou.motion.read_any` when that reader is installed)."""
    path = Path(path)
    if path.suffix == ".json":
        return read_motion_imitation(path, spec)
    if path.suffix == ".parquet":
        try:
            return MotionClip.load(path)
        except DataError as exc:
            if "not a MotionClip file" not in str(exc):
                raise
        from tiangou.motion import read_any  # a Go1 log in the platform's schema

        return read_any(path, robot=spec.name)
    try:
        from tiangou.motion import read_any  # type: ignore[attr-defined]
    except ImportError:
        raise DataError(f"{path}: unknown source format {path.suffix!r} (expected .json or .parquet)") from None
    return read_any(path)
