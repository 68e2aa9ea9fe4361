"""Go1 log → MotionClip: orientation and leg order converted, feet by forward kinematics if absent,
base position by leg odometry if absent (and said so in ``meta``)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from tiangou.motion import go1_log as S
from tiangou.motion.clip import MotionClip
from tiangou.motion.odometry import leg_odometry
from tiangou.motion.validate import validate_go1_log
from tiangou.robots import Kinematics, load_robot
from tiangou.robots.kinematics import body_quat


def contacts_from_force(force: np.ndarray, threshold: float | None = None) -> np.ndarray:
    """Stance flags (T, 4) from foot-force readings (T, 4) [N]: above ``threshold`` (default: 20% of the
    per-foot mean over the log, so raw sensor counts work as well as newtons)."""
    if threshold is None:
        threshold = 0.2 * float(np.mean(force)) if np.mean(force) > 0 else 1.0
    return force > threshold


def log_to_clip(df: pd.DataFrame, robot: str = "go1", source: str = "<log>", validate: bool = True) -> MotionClip:
    """A :class:`MotionClip` of ``robot`` from a Go1 log frame (schema :mod:`tiangou.motion.go1_log`).

    Root orientation: the IMU quaternion (w, x, y, z) → (x, y, z, w). Root position: ground truth
    ``base_*`` if present, else leg odometry (``meta["base_position"] = "leg odometry"``). Feet:
    ``foot_*`` if present, else forward kinematics of q at the root pose. Contacts: ``contact_*`` if
    present, else thresholded foot force. Gait: ``gait`` if present, else ``"unknown"``.
    """
    spec = load_robot(robot)
    if validate:
        validate_go1_log(df, source, spec.q_lower, spec.q_upper)
    n = len(df)
    t = df["t"].to_numpy(float)
    w, x, y, z = (df[c].to_numpy(float) for c in S.IMU_QUAT)
    quat = np.stack([x, y, z, w], axis=1)
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    q = df[S.Q].to_numpy(float)
    meta: dict = {"source": source, "source_format": "go1-log"}
    if all(c in df.columns for c in S.CONTACT):
        contacts = df[S.CONTACT].to_numpy(bool)
    elif all(c in df.columns for c in S.FOOT_FORCE):
        contacts = contacts_from_force(df[S.FOOT_FORCE].to_numpy(float))
        meta["contacts"] = "foot force threshold"
    else:
        contacts = np.ones((n, 4), bool)
        meta["contacts"] = "assumed (no contact or foot-force columns)"
    kin = Kinematics(spec)
    if all(c in df.columns for c in S.BASE_POS):
        pos = df[S.BASE_POS].to_numpy(float)
        meta["base_position"] = "ground truth"
    else:
        feet_b = kin.foot_positions(q)
        # feet_b are in the x-forward, z-up body frame: rotate them with the body's orientation
        pos = leg_odometry(body_quat(spec, quat), feet_b, contacts, kin.standing_height(q[0]))
        meta["base_position"] = "leg odometry"
    if all(c in df.columns for c in S.FOOT_POS):
        feet = df[S.FOOT_POS].to_numpy(float).reshape(n, 4, 3)
    else:
        feet = kin.foot_positions(q, pos, quat)
    gait = df["gait"].astype(str).to_numpy(object) if "gait" in df.columns else np.full(n, "unknown", object)
    return MotionClip(t - t[0], pos, quat, q, feet, contacts, gait, robot, meta)
