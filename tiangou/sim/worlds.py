"""N independent PyBullet worlds of one robot on a plane, stepped with a torque-mode PD.

Each world is its own DIRECT client (independent physics, independently seeded episodes).
PyBullet's default velocity motors are disabled and the PD torque τ = Kp (q* - q) - Kd q̇,
clamped to ±torque_limit, is computed in Python at every physics step (PyBullet's
POSITION_CONTROL motors cost about 2.7× as much). The PD is vectorised over worlds; state is
read with one batched call per quantity into preallocated arrays (no per-step allocation beyond
what PyBullet's tuples force).

The methods here are the simulation-backend seam (:class:`tiangou.sim.backends.Worlds`): the MuJoCo
backend (:class:`tiangou.sim.mujoco_worlds.MujocoWorlds`) has the same attributes and methods, so
the imitation task, the evaluation and the simulated robot above it do not know which one runs.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pybullet_data

from tiangou.robots.pybullet_model import BulletRobot, new_client
from tiangou.robots.spec import RobotSpec

#: column ranges of one world's row of :attr:`BulletWorlds.state` (the reference table uses the same)
STATE_SLICES: dict[str, slice] = {"q": slice(0, 12), "dq": slice(12, 24), "pos": slice(24, 27),
                                  "quat": slice(27, 31), "lin_vel": slice(31, 34), "ang_vel": slice(34, 37)}
STATE_SIZE = 37


class WorldArrays:
    """The arrays every backend's worlds hold and the code they share (what they mean:
    :class:`tiangou.sim.backends.Worlds`, the protocol of the seam); arrays have a leading axis of length n."""

    backend = ""
    # views into ``state`` (layout: STATE_SLICES), set by _init_arrays
    q: np.ndarray
    dq: np.ndarray
    pos: np.ndarray
    quat: np.ndarray
    lin_vel: np.ndarray
    ang_vel: np.ndarray

    def _init_arrays(self, spec: RobotSpec, n: int, kp: float, kd: float, torque_limit: np.ndarray) -> None:
        self.spec = spec
        self.n = n
        self.kp, self.kd = float(kp), float(kd)
        self.torque_limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (12,)).copy()
        # one contiguous state row per world, so the reward takes all its differences in one go;
        # q, dq, pos, quat, lin_vel and ang_vel are views into it (layout: STATE_SLICES)
        self.state = np.zeros((n, STATE_SIZE))
        for name, sl in STATE_SLICES.items():
            setattr(self, name, self.state[:, sl])
        self.rot = np.zeros((n, 3, 3))  # world-from-base rotation matrices
        self._rot_flat = self.rot.reshape(n, 9)
        self.tau = np.zeros((n, 12))
        self.foot_contact = np.zeros((n, 4), dtype=bool)
        self.other_contact = np.zeros(n, dtype=bool)
        self.friction = np.ones(n)

    def _init_masses(self, base_mass0: float, total_mass0: float) -> None:
        self.base_mass0, self.total_mass0 = float(base_mass0), float(total_mass0)
        self.base_mass = np.full(self.n, self.base_mass0)

    def total_mass(self, i: int) -> float:
        """Robot mass [kg] of world ``i`` including base-mass changes."""
        return self.total_mass0 - self.base_mass0 + float(self.base_mass[i])

    def _python_pd(self, target: np.ndarray, substeps: int, previous: np.ndarray | None,
                   delay: np.ndarray | None) -> None:
        """``substeps`` physics steps of the PD computed here at each one (joints read, torques applied)."""
        held = target if previous is None else previous  # a delay needs the previous target
        for k in range(substeps):
            self.read_joints()
            aim = target if delay is None else np.where((k < delay)[:, None], held, target)
            self.step_torque(self.kp * (aim - self.q) - self.kd * self.dq)

    def read_joints(self) -> None:
        """Refresh ``q`` and ``dq`` only (each backend has its own)."""
        raise NotImplementedError

    def step_torque(self, tau: np.ndarray) -> None:
        """One physics step with joint torques ``tau`` (each backend has its own)."""
        raise NotImplementedError


class BulletWorlds(WorldArrays):
    """``n`` PyBullet worlds (the attributes of :class:`tiangou.sim.backends.Worlds`)."""

    backend = "pybullet"

    def __init__(self, spec: RobotSpec, n: int, sim_dt: float, kp: float, kd: float, torque_limit: np.ndarray):
        self._init_arrays(spec, n, kp, kd, torque_limit)
        self.clients: list[int] = []
        self.robots: list[BulletRobot] = []
        self.planes: list[int] = []
        for _ in range(n):
            client = new_client(timestep=sim_dt, plane=False)
            pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
            self.planes.append(pb.loadURDF("plane.urdf", physicsClientId=client))
            robot = BulletRobot(spec, client, base_pos=(0, 0, 1.0))
            robot.enable_torque_control()
            self.clients.append(client)
            self.robots.append(robot)
        r0 = self.robots[0]
        self.ids = [r.id for r in self.robots]
        self.joints = r0.joints.tolist()
        self.feet = r0.feet.tolist()
        self._foot_set = set(self.feet)
        self.num_links = len(r0.joint_types)
        self._init_masses(pb.getDynamicsInfo(r0.id, -1, physicsClientId=self.clients[0])[0],
                          sum(pb.getDynamicsInfo(r0.id, j, physicsClientId=self.clients[0])[0]
                              for j in range(-1, self.num_links)))

    # -- configuration ---------------------------------------------------------------------------
    def set_dynamics(self, i: int, friction: float, base_mass: float) -> None:
        """Ground/foot lateral friction and base mass [kg] of world ``i``."""
        c, rid = self.clients[i], self.ids[i]
        pb.changeDynamics(self.planes[i], -1, lateralFriction=friction, physicsClientId=c)
        for f in self.feet:
            pb.changeDynamics(rid, f, lateralFriction=friction, physicsClientId=c)
        pb.changeDynamics(rid, -1, mass=base_mass, physicsClientId=c)
        self.base_mass[i] = base_mass
        self.friction[i] = friction

    def ground_friction(self, i: int) -> float:
        """The foot–ground friction coefficient world ``i`` simulates, read back from the simulator
        (Bullet multiplies the two bodies' coefficients)."""
        c = self.clients[i]
        plane = pb.getDynamicsInfo(self.planes[i], -1, physicsClientId=c)[1]
        return plane * pb.getDynamicsInfo(self.ids[i], self.feet[0], physicsClientId=c)[1]

    def simulated_base_mass(self, i: int) -> float:
        """Base mass [kg] of world ``i`` as the simulator has it."""
        return pb.getDynamicsInfo(self.ids[i], -1, physicsClientId=self.clients[i])[0]

    def reset(self, i: int, q, dq, pos, quat, lin_vel, ang_vel) -> None:
        """Teleport world ``i`` to a full state (joint angles/velocities (12,), base pose and velocity)."""
        c, rid = self.clients[i], self.ids[i]
        pb.resetBasePositionAndOrientation(rid, pos.tolist(), quat.tolist(), physicsClientId=c)
        pb.resetBaseVelocity(rid, lin_vel.tolist(), ang_vel.tolist(), physicsClientId=c)
        for j, qi, dqi in zip(self.joints, q.tolist(), dq.tolist(), strict=True):
            pb.resetJointState(rid, j, qi, dqi, physicsClientId=c)

    def set_base_state(self, i: int, pos, quat, lin_vel=None, ang_vel=None) -> None:
        """Move world ``i``'s base to ``pos`` / ``quat`` (x, y, z, w), joints untouched; velocities
        are set where given."""
        c, rid = self.clients[i], self.ids[i]
        pb.resetBasePositionAndOrientation(rid, list(map(float, pos)), list(map(float, quat)), physicsClientId=c)
        if lin_vel is not None or ang_vel is not None:
            v, w = pb.getBaseVelocity(rid, physicsClientId=c)
            pb.resetBaseVelocity(rid, list(v if lin_vel is None else map(float, lin_vel)),
                                 list(w if ang_vel is None else map(float, ang_vel)), physicsClientId=c)

    # -- stepping --------------------------------------------------------------------------------
    def step(self, target: np.ndarray, substeps: int, previous: np.ndarray | None = None,
             delay: np.ndarray | None = None) -> None:
        """Run ``substeps`` physics steps of PD towards ``target`` (n, 12) [rad].

        With ``delay`` (n,) [physics steps], world i keeps aiming at ``previous`` for its first
        delay[i] steps (action latency).
        """
        q, dq, tau, lim = self.q, self.dq, self.tau, self.torque_limit
        ids, clients, joints = self.ids, self.clients, self.joints
        get, setm, stepsim, torque = pb.getJointStates, pb.setJointMotorControlArray, pb.stepSimulation, pb.TORQUE_CONTROL
        aim = target
        held = target if previous is None else previous  # a delay needs the previous target
        for k in range(substeps):
            for i in range(self.n):
                st = get(ids[i], joints, physicsClientId=clients[i])
                q[i] = [s[0] for s in st]
                dq[i] = [s[1] for s in st]
            if delay is not None:
                aim = np.where((k < delay)[:, None], held, target)
            np.clip(self.kp * (aim - q) - self.kd * dq, -lim, lim, out=tau)
            for i in range(self.n):
                setm(ids[i], joints, torque, forces=tau[i].tolist(), physicsClientId=clients[i])
                stepsim(physicsClientId=clients[i])

    def read_joints(self) -> None:
        """Refresh ``q`` and ``dq`` only (what a per-physics-step controller needs)."""
        q, dq = self.q, self.dq
        for i in range(self.n):
            st = pb.getJointStates(self.ids[i], self.joints, physicsClientId=self.clients[i])
            q[i] = [s[0] for s in st]
            dq[i] = [s[1] for s in st]

    def step_torque(self, tau: np.ndarray) -> None:
        """One physics step with joint torques ``tau`` (n, 12) [N·m], clamped to ±torque_limit (the
        torques are then in :attr:`tau`)."""
        np.clip(tau, -self.torque_limit, self.torque_limit, out=self.tau)
        for i in range(self.n):
            pb.setJointMotorControlArray(self.ids[i], self.joints, pb.TORQUE_CONTROL, forces=self.tau[i].tolist(),
                                         physicsClientId=self.clients[i])
            pb.stepSimulation(physicsClientId=self.clients[i])

    def push_base(self, i: int, force, point) -> None:
        """Apply ``force`` [N] (world frame) at ``point`` [m] (world) on world ``i``'s base during the next
        physics step."""
        pb.applyExternalForce(self.ids[i], -1, list(map(float, force)), list(map(float, point)), pb.WORLD_FRAME,
                              physicsClientId=self.clients[i])

    def read_state(self) -> None:
        """Refresh every state array from the simulators (see class docstring)."""
        foot_set, feet, joints, state, rot = self._foot_set, self.feet, self.joints, self.state, self._rot_flat
        for i in range(self.n):
            c, rid = self.clients[i], self.ids[i]
            st = pb.getJointStates(rid, joints, physicsClientId=c)
            p, o = pb.getBasePositionAndOrientation(rid, physicsClientId=c)
            v, w = pb.getBaseVelocity(rid, physicsClientId=c)
            state[i] = [s[0] for s in st] + [s[1] for s in st] + list(p + o + v + w)
            rot[i] = pb.getMatrixFromQuaternion(o)
            links = {cp[3] for cp in pb.getContactPoints(rid, self.planes[i], physicsClientId=c)}
            self.foot_contact[i] = [f in links for f in feet]
            self.other_contact[i] = bool(links - foot_set)

    def close(self) -> None:
        for c in self.clients:
            if pb.isConnected(c):
                pb.disconnect(c)
        self.clients = []
