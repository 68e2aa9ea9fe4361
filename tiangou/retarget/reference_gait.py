"""Kinematic reference gaits built from a robot's FK: a source clip with known ground truth.

The body moves at a constant forward speed and yaw rate at a fixed height; each foot is planted
in the world during stance (the first ``duty`` of its cycle after its phase offset) and swings in
a sine arc of ``swing_height`` to a touchdown point under its hip half a stance ahead. Joint angles
come from a damped Newton IK on :class:`Kinematics` (no PyBullet), so the clip's q, feet and root
are exactly consistent. ``stance_drift`` [m/s] makes planted feet slide (a faulty source), which
is what contact consistency must undo. Used by the tests and the benchmark; the ablation itself
runs on the simulated Go1 under MPC.
"""

from __future__ import annotations

import numpy as np

from tiangou.motion.clip import MotionClip
from tiangou.robots.kinematics import Kinematics, urdf_base_quat
from tiangou.robots.spec import RobotSpec
from tiangou.transforms import quat_to_matrix

OFFSETS = {"Trot": (0.0, 0.5, 0.5, 0.0), "Pace": (0.0, 0.5, 0.0, 0.5), "Bound": (0.0, 0.0, 0.5, 0.5)}


def leg_ik(kin: Kinematics, feet_base: np.ndarray, q0: np.ndarray, iterations: int = 30) -> np.ndarray:
    """Joint angles (B, 12) [rad] placing the feet at ``feet_base`` (B, 4, 3) [m, base frame]; start q0 (12,)."""
    q = np.tile(np.asarray(q0, dtype=float), (feet_base.shape[0], 1))
    for _ in range(iterations):
        err = feet_base - kin.foot_positions(q)
        if np.abs(err).max() < 1e-9:
            break
        jac = kin.foot_jacobian(q)  # (B, 4, 3, 3)
        dq = np.linalg.solve(jac + 1e-9 * np.eye(3), err[..., None])[..., 0]
        q = q + np.clip(dq, -0.3, 0.3).reshape(q.shape)
    return q


def reference_gait(spec: RobotSpec, gait: str = "Trot", seconds: float = 2.0, rate: float = 100.0, vx: float = 0.4,
                   yaw_rate: float = 0.0, period: float = 0.36, duty: float = 0.5, swing_height: float = 0.06,
                   stance_drift: tuple[float, float] = (0.0, 0.0)) -> MotionClip:
    """A constructed ``gait`` of ``spec`` (see module docstring); shapes as in :class:`MotionClip`."""
    kin = Kinematics(spec)
    n = int(round(seconds * rate)) + 1
    t = np.arange(n) / rate
    height = kin.standing_height()
    yaw = yaw_rate * t
    root_pos = np.zeros((n, 3))
    root_pos[:, 0] = np.cumsum(vx * np.cos(yaw)) / rate
    root_pos[:, 1] = np.cumsum(vx * np.sin(yaw)) / rate
    root_pos[:, 2] = height
    root_quat = np.stack([np.zeros(n), np.zeros(n), np.sin(yaw / 2), np.cos(yaw / 2)], axis=-1)
    rot = quat_to_matrix(root_quat)
    nominal = kin.foot_positions(spec.default_q)[0]  # (4, 3) base frame
    nominal_world = root_pos[:, None, :] + np.einsum("tij,lj->tli", rot, nominal)
    offsets = np.asarray(OFFSETS.get(gait, OFFSETS["Trot"]))
    phase = (t[:, None] / period - offsets[None, :]) % 1.0  # (T, 4)
    contacts = phase < duty
    feet = np.empty((n, 4, 3))
    stance_time = duty * period
    drift = np.array([*stance_drift, 0.0])
    for leg in range(4):
        anchor, anchor_t = None, 0.0
        for i in range(n):
            if contacts[i, leg]:
                if anchor is None or not contacts[i - 1, leg]:
                    anchor, anchor_t = nominal_world[i, leg].copy(), t[i]
                    anchor[2] = spec.foot_radius
                feet[i, leg] = anchor + drift * (t[i] - anchor_t)
            else:
                s = (phase[i, leg] - duty) / (1.0 - duty)  # 0 → 1 over the swing
                lift = anchor if anchor is not None else nominal_world[i, leg]
                land = nominal_world[i, leg] + np.array([vx * stance_time / 2 * np.cos(yaw[i]),
                                                         vx * stance_time / 2 * np.sin(yaw[i]), 0.0])
                feet[i, leg, :2] = (1 - s) * lift[:2] + s * land[:2]
                feet[i, leg, 2] = spec.foot_radius + swing_height * np.sin(np.pi * s)
    feet_base = np.einsum("tji,tlj->tli", rot, feet - root_pos[:, None, :])
    q = leg_ik(kin, feet_base, spec.default_q)
    root_quat = urdf_base_quat(spec, root_quat)  # a clip keeps the URDF base's orientation (base_rotation)
    feet = kin.foot_positions(q, root_pos, root_quat)
    return MotionClip(t, root_pos, root_quat, q, feet, contacts, np.full(n, gait, dtype=object), spec.name,
                      {"source": "reference_gait", "vx": vx, "yaw_rate": yaw_rate})
