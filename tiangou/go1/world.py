"""The Go1 in a PyBullet world under torque control: state read-out, contact sensing, body inertia."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pybullet_data

from tiangou.go1.controller import RobotState
from tiangou.robots import Kinematics, RobotSpec
from tiangou.robots.pybullet_model import BulletRobot
from tiangou.transforms import quat_to_matrix


class Go1World:
    """A DIRECT PyBullet client at ``hz`` with a plane of friction ``friction`` and the Go1 standing on it."""

    def __init__(self, spec: RobotSpec, hz: float, friction: float, contact_threshold: float):
        self.client = pb.connect(pb.DIRECT)
        self.dt = 1.0 / hz
        pb.setGravity(0, 0, -9.81, physicsClientId=self.client)
        pb.setTimeStep(self.dt, physicsClientId=self.client)
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self.client)
        self.plane = pb.loadURDF("plane.urdf", physicsClientId=self.client)
        pb.changeDynamics(self.plane, -1, lateralFriction=friction, physicsClientId=self.client)
        height = Kinematics(spec).standing_height()
        self.robot = BulletRobot(spec, self.client, base_pos=(0.0, 0.0, height))
        for link in self.robot.feet:
            pb.changeDynamics(self.robot.id, int(link), lateralFriction=friction, physicsClientId=self.client)
        self.robot.reset(spec.default_q, (0.0, 0.0, height + 0.002))
        self.robot.enable_torque_control()
        self.contact_threshold = contact_threshold
        self._foot_slot = {int(link): i for i, link in enumerate(self.robot.feet)}
        self._gravity = np.zeros(12)
        self._reads = 0
        self.gravity_every = max(1, int(round(0.01 * hz)))  # legs move little in 10 ms

    def close(self) -> None:
        pb.disconnect(self.client)

    def mass_and_inertia(self) -> tuple[float, np.ndarray, np.ndarray]:
        """Total mass [kg], composite inertia (3, 3) [kg·m²] about the whole-body COM in the base frame,
        and that COM's offset from the base origin (3,) [m] in the base frame, in the current pose.

        The legs carry about half of the Go1's mass, so the COM sits several centimetres below
        the trunk origin; the MPC's lever arms and inertia must be about this point.
        """
        rid, cid = self.robot.id, self.client
        pos, quat = self.robot.base_pose()
        r_base = quat_to_matrix(quat)
        parts = []
        for link in range(-1, pb.getNumJoints(rid, physicsClientId=cid)):
            info = pb.getDynamicsInfo(rid, link, physicsClientId=cid)
            m, diag = info[0], np.array(info[2])
            if link == -1:
                com, r_inertial = pos + r_base @ np.array(info[3]), r_base @ quat_to_matrix(np.array(info[4]))
            else:
                state = pb.getLinkState(rid, link, computeForwardKinematics=True, physicsClientId=cid)
                com, r_inertial = np.array(state[0]), quat_to_matrix(np.array(state[1]))
            parts.append((m, r_base.T @ (com - pos), r_base.T @ r_inertial, diag))
        total = sum(p[0] for p in parts)
        centre = sum(p[0] * p[1] for p in parts) / total
        inertia = np.zeros((3, 3))
        for m, d, r_b, diag in parts:
            d = d - centre
            inertia += r_b @ np.diag(diag) @ r_b.T + m * (d @ d * np.eye(3) - np.outer(d, d))
        return total, inertia, centre

    def foot_forces(self) -> np.ndarray:
        """Normal ground force on each foot (4,) [N]."""
        out = np.zeros(4)
        for c in pb.getContactPoints(bodyA=self.robot.id, bodyB=self.plane, physicsClientId=self.client):
            slot = self._foot_slot.get(c[3])
            if slot is not None:
                out[slot] += c[9]
        return out

    def leg_gravity_torque(self, q: np.ndarray, pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """Joint torques (12,) [N·m] that hold the legs' own weight with the base at rest in pose (pos, quat).

        Half the Go1's mass is in its legs; without this term the massless-leg map τ = Jᵀf makes the
        feet push with forces the MPC never asked for (the body drifts backwards in a stand).
        """
        zeros = [0.0] * 18
        tau = pb.calculateInverseDynamics(self.robot.id, [*pos, *quat, *q], zeros, zeros, flags=1,
                                          physicsClientId=self.client)
        return np.asarray(tau[-12:])

    def state(self, forces: np.ndarray) -> RobotState:
        q, dq = self.robot.joint_state()
        pos, quat = self.robot.base_pose()
        vel, omega = self.robot.base_velocity()
        if self._reads % self.gravity_every == 0:
            self._gravity = self.leg_gravity_torque(q, pos, quat)
        self._reads += 1
        return RobotState(q, dq, pos, quat, vel, omega, forces > self.contact_threshold, self._gravity)

    def step(self, tau: np.ndarray) -> None:
        self.robot.apply_torque(tau)
        pb.stepSimulation(physicsClientId=self.client)
