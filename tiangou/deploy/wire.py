"""The robot link: channels, joint order and signs, and conversions between LCM messages and arrays.

Channels and types are walk-these-ways' (``go1_gym_deploy``), served on a robot by its
``lcm_position`` bridge, so the agent runs against that bridge unchanged:

=======================  =========================  ====================  ===========
channel                  type                       direction             rate
=======================  =========================  ====================  ===========
``leg_control_data``     ``leg_control_data_lcmt``  robot → agent         500 Hz
``state_estimator_data`` ``state_estimator_lcmt``   robot → agent         500 Hz
``rc_command``           ``rc_command_lcmt``        joystick → agent      any
``pd_plustau_targets``   ``pd_tau_targets_lcmt``    agent → robot         50 Hz
=======================  =========================  ====================  ===========

**Joint order and signs.** The platform orders joints FR, FL, RR, RL (Unitree's leg order) ×
(abduction, thigh, calf), with the signs of the robot's URDF joint axes. On the wire, slot ``i``
carries ``sign[i] · platform[order[i]]`` (:class:`JointMap`, section ``deploy.wire``). The default is
the identity: Unitree's motor order, which the lcm_position bridge forwards as it is, is the
platform's (FR_0 FR_1 FR_2 FL_0 … RL_2), and Unitree's axis signs are the Go1 URDF's; the simulated
Tiangou uses its own URDF's. A bridge with another order or sign convention is one YAML change.

**Base state.** ``quat`` is (w, x, y, z); ``omegaBody`` and ``vBody`` are in the base frame; ``p`` is
the base position [m] where the bridge estimates it (zeros otherwise: the agent needs only
orientation, angular velocity and joint state for the policy's observation).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tiangou.deploy.lcm_types import (
    leg_control_data_lcmt,
    pd_tau_targets_lcmt,
    rc_command_lcmt,
    state_estimator_lcmt,
)
from tiangou.errors import DeployError
from tiangou.transforms import quat_to_matrix

LEG_CONTROL = "leg_control_data"
STATE_ESTIMATOR = "state_estimator_data"
RC_COMMAND = "rc_command"
PD_TARGETS = "pd_plustau_targets"


def now_us() -> int:
    return int(time.time() * 1e6)


def open_lcm(url: str) -> Any:
    """An ``lcm.LCM`` on ``url``; a URL LCM cannot open is a :class:`DeployError` saying what to check."""
    import lcm

    try:
        return lcm.LCM(url)
    except RuntimeError as exc:
        raise DeployError(f"cannot open LCM at {url!r} ({exc}); for UDP multicast the host needs a multicast "
                          "route (e.g. `ip route add 224.0.0.0/4 dev lo`)") from None


def drain(lc: Any) -> None:
    """Handle every message already queued on ``lc`` without waiting; a signal's EINTR ends the round."""
    try:
        while lc.handle_timeout(0) > 0:
            pass
    except OSError:
        pass


@dataclass(frozen=True)
class JointMap:
    """Platform ↔ wire joint vectors: ``wire[i] = sign[i] · platform[order[i]]``."""

    order: tuple[int, ...] = tuple(range(12))
    sign: tuple[float, ...] = (1.0,) * 12

    def __post_init__(self) -> None:
        if sorted(self.order) != list(range(12)) or len(self.sign) != 12:
            raise ValueError(f"JointMap: order must be a permutation of 0..11 and sign 12 values, got {self}")

    @classmethod
    def from_config(cls, cfg) -> JointMap:
        return cls(tuple(int(i) for i in cfg.order), tuple(float(s) for s in cfg.sign))

    def to_wire(self, platform: np.ndarray) -> np.ndarray:
        return np.asarray(self.sign) * np.asarray(platform, dtype=float)[list(self.order)]

    def to_platform(self, wire: np.ndarray) -> np.ndarray:
        out = np.empty(12)
        out[list(self.order)] = np.asarray(self.sign) * np.asarray(wire, dtype=float)
        return out

    def gains_to_wire(self, gains: np.ndarray) -> np.ndarray:
        """Per-joint gains (unsigned) in wire order."""
        return np.asarray(gains, dtype=float)[list(self.order)]


@dataclass
class RobotState:
    """The latest robot state in platform order and the platform's conventions.

    ``q``/``dq`` (12,) [rad, rad/s]; ``pos`` (3,) [m]; ``quat`` (4,) (x, y, z, w); ``lin_vel``/``ang_vel``
    (3,) world frame; ``contact`` (4,) in 0..1; ``t_joint``/``t_base``: arrival times [s, monotonic].
    """

    q: np.ndarray = field(default_factory=lambda: np.zeros(12))
    dq: np.ndarray = field(default_factory=lambda: np.zeros(12))
    pos: np.ndarray = field(default_factory=lambda: np.zeros(3))
    quat: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))
    lin_vel: np.ndarray = field(default_factory=lambda: np.zeros(3))
    ang_vel: np.ndarray = field(default_factory=lambda: np.zeros(3))
    contact: np.ndarray = field(default_factory=lambda: np.zeros(4))
    t_joint: float | None = None
    t_base: float | None = None

    @property
    def complete(self) -> bool:
        return self.t_joint is not None and self.t_base is not None

    def last_arrival(self) -> float | None:
        """Time of the older of the two streams' latest messages (the state is as fresh as its oldest part)."""
        if not self.complete:
            return None
        return min(self.t_joint, self.t_base)  # type: ignore[type-var]

    def as_row(self) -> np.ndarray:
        """The env's 37-column state row (``tiangou.sim.worlds.STATE_SLICES``)."""
        return np.concatenate([self.q, self.dq, self.pos, self.quat, self.lin_vel, self.ang_vel])


def apply_leg_control(state: RobotState, msg: leg_control_data_lcmt, joints: JointMap, t: float) -> None:
    state.q = joints.to_platform(msg.q)
    state.dq = joints.to_platform(msg.qd)
    state.t_joint = t


def apply_state_estimator(state: RobotState, msg: state_estimator_lcmt, t: float) -> None:
    w, x, y, z = (float(v) for v in msg.quat)
    quat = np.array([x, y, z, w])
    n = np.linalg.norm(quat)
    state.quat = quat / n if n > 0 else np.array([np.nan] * 4)
    rot = quat_to_matrix(state.quat) if n > 0 else np.full((3, 3), np.nan)
    state.pos = np.asarray(msg.p, dtype=float)
    state.ang_vel = rot @ np.asarray(msg.omegaBody, dtype=float)
    state.lin_vel = np.asarray(msg.vWorld, dtype=float)
    state.contact = np.asarray(msg.contact_estimate, dtype=float)
    state.t_base = t


def pd_message(q_des: np.ndarray, kp: np.ndarray, kd: np.ndarray, joints: JointMap, msg_id: int = 0,
               contact: np.ndarray | None = None) -> pd_tau_targets_lcmt:
    """A ``pd_tau_targets_lcmt`` for platform-order targets (qd_des and tau_ff zero)."""
    msg = pd_tau_targets_lcmt()
    msg.q_des = joints.to_wire(q_des).tolist()
    msg.qd_des = [0.0] * 12
    msg.tau_ff = [0.0] * 12
    msg.kp = joints.gains_to_wire(kp).tolist()
    msg.kd = joints.gains_to_wire(kd).tolist()
    msg.timestamp_us = now_us()
    msg.id = msg_id
    msg.robot_id = 0
    msg.se_contactState = (contact if contact is not None else np.zeros(4)).tolist()
    return msg


def decode_pd(msg: pd_tau_targets_lcmt, joints: JointMap) -> dict[str, np.ndarray]:
    """Platform-order arrays of a received PD command (the simulated robot's side of the bridge)."""
    inv = np.argsort(joints.order)
    return {"q_des": joints.to_platform(msg.q_des), "qd_des": joints.to_platform(msg.qd_des),
            "tau_ff": joints.to_platform(msg.tau_ff), "kp": np.asarray(msg.kp, dtype=float)[inv],
            "kd": np.asarray(msg.kd, dtype=float)[inv]}


def rc_message(forward: float = 0.0, turn: float = 0.0, lateral: float = 0.0, stop: bool = False,
               stop_switch: str = "left_upper_switch") -> rc_command_lcmt:
    """An ``rc_command_lcmt`` with sticks in [-1, 1]: ``forward`` = left_stick[1], ``lateral`` = left_stick[0],
    ``turn`` = right_stick[0] (positive: turn right, as on the Go1 remote)."""
    msg = rc_command_lcmt()
    msg.mode = 0
    msg.left_stick = [float(lateral), float(forward)]
    msg.right_stick = [float(turn), 0.0]
    msg.knobs = [0.0, 0.0]
    for name in ("left_upper_switch", "left_lower_left_switch", "left_lower_right_switch", "right_upper_switch",
                 "right_lower_left_switch", "right_lower_right_switch"):
        setattr(msg, name, 0)
    if stop:
        setattr(msg, stop_switch, 1)
    return msg
