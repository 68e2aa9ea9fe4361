"""A synthetic Tiangou trot clip, for development and tests only.

This is NOT a substitute for CAR-retargeted data (paper §III-B/C): it is a cyclic joint-space
trot made directly on Tiangou so that the environment can be built and tested before retargeted
clips exist. Joint angles oscillate around ``spec.default_q`` (diagonal pairs FR+RL and FL+RR in
anti-phase), the root moves forward at ``speed`` at the standing height, feet come from Tiangou's
forward kinematics and contacts from the phase (stance while the thigh sweeps backwards). Its
stance feet are not exactly fixed on the ground (no IK keeps them there).
"""

from __future__ import annotations

import numpy as np

from tiangou.motion.clip import MotionClip
from tiangou.robots.kinematics import Kinematics, urdf_base_quat
from tiangou.robots.spec import RobotSpec

#: phase offset (fraction of a cycle) per leg FR, FL, RR, RL: diagonal pairs move together.
TROT_OFFSETS = np.array([0.0, 0.5, 0.5, 0.0])


def synthetic_trot_clip(spec: RobotSpec, seconds: float = 4.0, fps: float = 50.0, speed: float = 0.5,
                        yaw_rate: float = 0.0, period: float = 0.5, lift: float = 0.35) -> MotionClip:
    """A trot of ``seconds`` [s] at ``fps`` [Hz]: forward ``speed`` [m/s], turning at ``yaw_rate`` [rad/s].

    ``period`` [s] is the gait cycle, ``lift`` [rad] the extra calf bend at mid-swing. The thigh
    amplitude is chosen so that a stance foot sweeps back about as far as the body advances in
    half a cycle. Returns a clip for ``spec.name`` with gait label ``"trot"``.
    """
    kin = Kinematics(spec)
    n = int(round(seconds * fps)) + 1
    t = np.arange(n) / fps
    height = kin.standing_height()
    leg_reach = height - spec.foot_radius  # thigh joint to foot, vertically [m]
    amp = min(0.4, speed * period / 2 / (2 * leg_reach))
    s = 2 * np.pi * ((t[:, None] / period + TROT_OFFSETS[None, :]) % 1.0)  # (T, 4) phase [rad]
    q = np.tile(spec.default_q, (n, 1))
    q[:, 1::3] += -amp * np.cos(s)  # thigh sweeps back during stance (s in [0, π)), forward in swing
    q[:, 2::3] += -lift * np.clip(-np.sin(s), 0.0, None)  # calf bends during swing only
    q = np.clip(q, spec.q_lower, spec.q_upper)

    yaw = yaw_rate * t
    # the root follows its heading; integrate the velocity in closed form (exact for constant rates)
    if abs(yaw_rate) > 1e-9:
        x = speed / yaw_rate * np.sin(yaw)
        y = speed / yaw_rate * (1 - np.cos(yaw))
    else:
        x, y = speed * t, np.zeros(n)
    root_pos = np.stack([x, y, np.full(n, height)], axis=1)
    root_quat = np.stack([np.zeros(n), np.zeros(n), np.sin(yaw / 2), np.cos(yaw / 2)], axis=1)
    root_quat = urdf_base_quat(spec, root_quat)  # a clip keeps the URDF base's orientation (base_rotation)
    feet = kin.foot_positions(q, root_pos, root_quat)
    contacts = s < np.pi
    return MotionClip(t, root_pos, root_quat, q, feet, contacts, np.full(n, "trot", dtype=object), spec.name,
                      {"source": "synthetic", "note": "synthetic reference for tests, not CAR data",
                       "speed": speed, "yaw_rate": yaw_rate, "period": period})
