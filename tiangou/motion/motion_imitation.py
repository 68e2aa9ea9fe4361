"""motion_imitation motion files (JSON): read into a MotionClip, and write one.

Format: ``{"LoopMode": "Wrap"|"None", "FrameDuration": dt [s], "EnableCycleOffsetPosition": bool,
"EnableCycleOffsetRotation": bool, "MotionWeight": w, "Frames": [[x, y, z, qx, qy, qz, qw, 12 joint
angles], ...]}``: root position [m], root quaternion (x, y, z, w) and joint angles [rad]. The source
robot's URDF gives the feet by forward kinematics; contacts are estimated from foot height and
speed (the file has none). Joint order is per leg (hip, thigh, calf) with legs FR, FL, RR, RL
(``leg_order="FR"``, as the A1/Laikago files) or FL, FR, RL, RR (``leg_order="FL"``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from tiangou.errors import DataError
from tiangou.motion.clip import MotionClip
from tiangou.motion.validate import check_finite, check_joints, check_quaternions
from tiangou.paths import atomic_write
from tiangou.robots import Kinematics, load_robot

#: permutation of the 12 joints between FR-first (platform) and FL-first leg order (its own inverse)
FL_FIRST = np.array([3, 4, 5, 0, 1, 2, 9, 10, 11, 6, 7, 8])
FIELDS = [f"Frames[:, {i}]" for i in range(19)]


def estimate_contacts(feet: np.ndarray, dt: float, height: float = 0.03, speed: float = 0.3) -> np.ndarray:
    """Stance flags (T, 4): a foot within ``height`` [m] of its lowest point and slower than ``speed`` [m/s]."""
    ground = feet[:, :, 2].min(axis=0, keepdims=True)
    vel = np.linalg.norm(np.gradient(feet[:, :, :2], dt, axis=0), axis=2)
    return (feet[:, :, 2] - ground < height) & (vel < speed)


def read_motion_imitation(path: str | Path, robot: str = "go1", leg_order: str = "FR", gait: str | None = None) -> MotionClip:
    """A clip of ``robot`` (a name or a robot YAML path) from a motion_imitation JSON file."""
    path = Path(path)
    src = str(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise DataError(f"{src}: file not found") from None
    except json.JSONDecodeError as exc:
        raise DataError(f"{src}: not valid JSON (truncated?): {exc}") from None
    if not isinstance(data, dict):
        raise DataError(f"{src}: expected a JSON object with 'Frames' and 'FrameDuration'")
    for key in ("Frames", "FrameDuration"):
        if key not in data:
            raise DataError(f"{src}: missing field {key!r}")
    dt = data["FrameDuration"]
    if not isinstance(dt, int | float) or not dt > 0:
        raise DataError(f"{src}: field 'FrameDuration': expected a positive number of seconds, got {dt!r}")
    frames = data["Frames"]
    if not isinstance(frames, list) or len(frames) < 2:
        raise DataError(f"{src}: field 'Frames': expected at least 2 frames, got {len(frames) if isinstance(frames, list) else frames!r}")
    for i, f in enumerate(frames):
        if not isinstance(f, list) or len(f) != 19:
            n = len(f) if isinstance(f, list) else type(f).__name__
            raise DataError(f"{src}: field 'Frames' row {i}: expected 19 values (3 position, 4 quaternion, 12 joints), got {n}")
    try:
        arr = np.asarray(frames, dtype=float)
    except (TypeError, ValueError):
        raise DataError(f"{src}: field 'Frames': values must be numbers") from None
    check_finite(arr, FIELDS, src)
    check_quaternions(arr[:, 3:7], FIELDS[3:7], src)
    q = arr[:, 7:]
    if leg_order == "FL":
        q = q[:, FL_FIRST]
    elif leg_order != "FR":
        raise DataError(f"{src}: leg_order must be 'FR' or 'FL', got {leg_order!r}")
    spec = load_robot(robot)
    q = spec.joints_from_log(q)  # the robot YAML's joint_directions / joint_offsets
    check_joints(q, spec.q_lower, spec.q_upper, FIELDS[7:], src)
    n = arr.shape[0]
    t = np.arange(n) * float(dt)
    quat = arr[:, 3:7] / np.linalg.norm(arr[:, 3:7], axis=1, keepdims=True)
    feet = Kinematics(spec).foot_positions(q, arr[:, :3], quat)
    contacts = estimate_contacts(feet, float(dt))
    label = gait or str(data.get("Gait", path.stem))
    meta = {"source": src, "source_format": "motion_imitation", "loop_mode": data.get("LoopMode", "None"),
            "contacts": "estimated from foot height and speed", "leg_order_in_file": leg_order}
    return MotionClip(t, arr[:, :3], quat, q, feet, contacts, np.full(n, label, object), spec.name, meta)


def write_motion_imitation(clip: MotionClip, path: str | Path, loop_mode: str = "None", leg_order: str = "FR") -> Path:
    """Write a clip as a motion_imitation JSON file (uniform rate assumed: FrameDuration = clip.dt)."""
    q = clip.q[:, FL_FIRST] if leg_order == "FL" else clip.q
    frames = np.concatenate([clip.root_pos, clip.root_quat, q], axis=1)
    data = {"LoopMode": loop_mode, "FrameDuration": clip.dt, "EnableCycleOffsetPosition": True,
            "EnableCycleOffsetRotation": True, "MotionWeight": 1.0, "Frames": np.round(frames, 6).tolist()}
    path = Path(path)
    with atomic_write(path) as tmp:
        tmp.write_text(json.dumps(data))
    return path
