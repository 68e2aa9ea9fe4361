"""A RobotSpec loaded into a PyBullet client: joints looked up by name, torque-mode PD.

PyBullet reorders joints when fixed links are merged, so every joint and link is found by name.
:meth:`BulletRobot.enable_torque_control` turns off the default velocity motors, after which
:meth:`apply_pd` computes the PD torque in Python at every physics step (cheaper than PyBullet's
POSITION_CONTROL motors) and clamps it to the robot's torque limits.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from tiangou.errors import RobotSpecError
from tiangou.robots.spec import RobotSpec


class BulletRobot:
    """One robot in one PyBullet client (``client`` is a physics client id)."""

    def __init__(self, spec: RobotSpec, client: int, base_pos=(0.0, 0.0, 0.6), base_quat=(0.0, 0.0, 0.0, 1.0),
                 fixed_base: bool = False):
        self.spec = spec
        self.client = client
        self.id = pb.loadURDF(str(spec.urdf_path), base_pos, base_quat, useFixedBase=fixed_base,
                              flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
        names: dict[str, int] = {}
        links: dict[str, int] = {pb.getBodyInfo(self.id, physicsClientId=client)[0].decode(): -1}
        self.joint_types: dict[int, int] = {}
        for j in range(pb.getNumJoints(self.id, physicsClientId=client)):
            info = pb.getJointInfo(self.id, j, physicsClientId=client)
            names[info[1].decode()] = j
            links[info[12].decode()] = j
            self.joint_types[j] = info[2]
        self.joint_index = names
        self.link_index = links
        try:
            self.joints = np.array([names[n] for n in spec.joint_names])
            self.feet = np.array([links[n] for n in spec.foot_links])
        except KeyError as exc:
            raise RobotSpecError(f"{spec.source}: {exc.args[0]!r} not found in {spec.urdf_path}") from None
        self.torque_limits = spec.torque_limits
        self.torque_mode = False

    def enable_torque_control(self) -> None:
        """Disable the default velocity motors of every non-fixed joint (then torques drive them)."""
        for j, kind in self.joint_types.items():
            if kind != pb.JOINT_FIXED:
                pb.setJointMotorControl2(self.id, j, pb.VELOCITY_CONTROL, force=0.0, physicsClientId=self.client)
        self.torque_mode = True

    def reset(self, q: np.ndarray, base_pos, base_quat=(0.0, 0.0, 0.0, 1.0), dq: np.ndarray | None = None,
              base_lin_vel=(0.0, 0.0, 0.0), base_ang_vel=(0.0, 0.0, 0.0)) -> None:
        """Teleport to joint angles q (12,) [rad] and base pose; velocities default to zero."""
        pb.resetBasePositionAndOrientation(self.id, base_pos, base_quat, physicsClientId=self.client)
        pb.resetBaseVelocity(self.id, base_lin_vel, base_ang_vel, physicsClientId=self.client)
        dq = np.zeros(12) if dq is None else dq
        for j, qi, dqi in zip(self.joints, q, dq, strict=True):
            pb.resetJointState(self.id, int(j), float(qi), float(dqi), physicsClientId=self.client)

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles [rad] and velocities [rad/s], each shape (12,)."""
        states = pb.getJointStates(self.id, self.joints.tolist(), physicsClientId=self.client)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def base_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Base position [m] (3,) and orientation (x, y, z, w) (4,)."""
        p, q = pb.getBasePositionAndOrientation(self.id, physicsClientId=self.client)
        return np.array(p), np.array(q)

    def base_velocity(self) -> tuple[np.ndarray, np.ndarray]:
        """Base linear [m/s] and angular [rad/s] velocity in the world frame."""
        v, w = pb.getBaseVelocity(self.id, physicsClientId=self.client)
        return np.array(v), np.array(w)

    def foot_positions(self) -> np.ndarray:
        """Foot-link frame origins in the world [m], shape (4, 3)."""
        states = pb.getLinkStates(self.id, self.feet.tolist(), computeForwardKinematics=True, physicsClientId=self.client)
        return np.array([s[4] for s in states])

    def pd_torque(self, q_target: np.ndarray, q: np.ndarray, dq: np.ndarray, kp: float | None = None,
                  kd: float | None = None) -> np.ndarray:
        """PD torque [N·m] (12,) towards q_target, clamped to the torque limits."""
        kp = self.spec.kp if kp is None else kp
        kd = self.spec.kd if kd is None else kd
        tau = kp * (q_target - q) - kd * dq
        return np.clip(tau, -self.torque_limits, self.torque_limits)

    def apply_torque(self, tau: np.ndarray) -> None:
        pb.setJointMotorControlArray(self.id, self.joints.tolist(), pb.TORQUE_CONTROL, forces=tau.tolist(),
                                     physicsClientId=self.client)

    def apply_pd(self, q_target: np.ndarray) -> np.ndarray:
        """Read the joints, apply the clamped PD torque and return it (12,)."""
        q, dq = self.joint_state()
        tau = self.pd_torque(q_target, q, dq)
        self.apply_torque(tau)
        return tau


def new_client(gui: bool = False, timestep: float = 0.002, gravity: float = -9.81, plane: bool = True) -> int:
    """A fresh PyBullet client (DIRECT unless ``gui``) with gravity, timestep and a ground plane."""
    import pybullet_data

    client = pb.connect(pb.GUI if gui else pb.DIRECT)
    pb.setGravity(0, 0, gravity, physicsClientId=client)
    pb.setTimeStep(timestep, physicsClientId=client)
    if plane:
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
        pb.loadURDF("plane.urdf", physicsClientId=client)
    return client
