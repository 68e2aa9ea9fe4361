"""The Go1 locomotion controller: gait programme → stance forces by convex MPC, swing legs by joint PD.

Per physics step (``hz``): the programme gives the planned stance legs; a planned-swing foot that
touches the ground late in its swing (after ``swing.early_contact``) is switched to stance early
(contact detection). Stance legs apply τ = Jᵀ(−Rᵀ f) with the MPC's world-frame ground force f;
swing legs follow a Raibert-placed clearance trajectory through joint PD, the joint targets found
by one damped Newton step on the leg's Jacobian.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tiangou.go1.config import GaitsConfig
from tiangou.go1.legs import LegKinematics, damped_solve
from tiangou.go1.mpc import ConvexMPC
from tiangou.go1.scheduler import GaitProgramme
from tiangou.go1.swing import raibert_target, swing_point
from tiangou.robots import RobotSpec
from tiangou.transforms import quat_to_matrix, rpy_of


@dataclass
class RobotState:
    """What the controller reads each step (world frame unless noted)."""

    q: np.ndarray  # joint angles (12,) [rad]
    dq: np.ndarray  # joint velocities (12,) [rad/s]
    pos: np.ndarray  # base position (3,) [m]
    quat: np.ndarray  # base orientation (x, y, z, w)
    vel: np.ndarray  # base linear velocity (3,) [m/s]
    omega: np.ndarray  # base angular velocity (3,) [rad/s]
    touching: np.ndarray  # foot touches the ground (4,) bool
    tau_gravity: np.ndarray | None = None  # joint torques holding the legs' own weight (12,) [N·m]


@dataclass
class ControlOutput:
    tau: np.ndarray  # joint torques (12,) [N·m], clamped
    stance: np.ndarray  # legs the controller treats as stance (4,) bool
    forces: np.ndarray  # MPC ground forces (4, 3) [N] world
    feet_world: np.ndarray  # foot positions (4, 3) [m]
    command: np.ndarray  # (vx, vy, yaw rate) body frame
    gait: str


@dataclass
class _Swing:
    start: np.ndarray = field(default_factory=lambda: np.zeros((4, 3)))
    active: np.ndarray = field(default_factory=lambda: np.zeros(4, bool))
    anchor: np.ndarray | None = None  # where each stance foot touched down (4, 3) [m] world


class Go1Controller:
    def __init__(self, spec: RobotSpec, cfg: GaitsConfig, programme: GaitProgramme, mass: float,
                 inertia: np.ndarray, hz: float, com_offset: np.ndarray | None = None):
        self.spec, self.cfg, self.programme = spec, cfg, programme
        self.legs = LegKinematics(spec)
        self.mpc = ConvexMPC(cfg.mpc, mass, inertia)
        self.dt = 1.0 / hz
        self.solve_every = max(1, int(round(cfg.mpc.solve_every * hz)))
        self._step = 0
        self._forces = np.zeros((4, 3))
        self._swing = _Swing()
        self._stance_prev = np.ones(4, bool)
        self._goal: np.ndarray | None = None  # commanded (x, y, yaw) of the COM [m, m, rad]
        # integral reference correction of (roll [rad], pitch [rad], height [m]): the single-body model
        # misses the legs' own dynamics, so a steady error (sinking, slow pitch creep) is otherwise
        # never removed
        self._integ = np.zeros(3)
        nominal = self.legs.kin.foot_positions(spec.default_q)[0]
        self.nominal_xy = nominal.copy()
        self.nominal_xy[:, 2] = 0.0
        self.ground_z = spec.foot_radius
        self.limits = spec.torque_limits
        self.com_offset = np.zeros(3) if com_offset is None else np.asarray(com_offset, float)

    def _reference(self, st: RobotState, com: np.ndarray, rpy: np.ndarray, cmd: np.ndarray, height: float) -> tuple[np.ndarray, np.ndarray]:
        """MPC state (13,) of the COM now and the reference (N, 13): command integrated from now."""
        n, dt = self.cfg.mpc.horizon, self.cfg.mpc.dt
        x0 = np.concatenate([rpy, com, st.omega, st.vel, [9.81]])
        ref = np.zeros((n, 13))
        # the reference starts from the commanded pose (integrated command), kept within reach of
        # the actual one, so position and yaw errors are fed back instead of forgotten every solve
        if self._goal is None:
            self._goal = np.array([com[0], com[1], rpy[2]])
        self._goal[:2] = com[:2] + np.clip(self._goal[:2] - com[:2], -0.3, 0.3)
        self._goal[2] = rpy[2] + np.clip(np.angle(np.exp(1j * (self._goal[2] - rpy[2]))), -0.1, 0.1)
        yaw, p = self._goal[2], self._goal[:2].copy()
        height = height + self.com_offset[2]  # the reference is the trunk's height; the model's point is the COM
        m = self.cfg.mpc
        err = np.array([-rpy[0], -rpy[1], height - com[2]])
        lim = np.asarray(m.integral_limit)
        self._integ = np.clip(self._integ + np.asarray(m.integral_gain) * err * m.solve_every, -lim, lim)
        roll_ref, pitch_ref = self._integ[0], self._integ[1]
        height = height + self._integ[2]
        for k in range(n):
            yaw_k = yaw + cmd[2] * (k + 1) * dt
            c, s = np.cos(yaw_k), np.sin(yaw_k)
            v = np.array([c * cmd[0] - s * cmd[1], s * cmd[0] + c * cmd[1]])
            p = p + v * dt
            ref[k] = [roll_ref, pitch_ref, yaw_k, p[0], p[1], height, 0.0, 0.0, cmd[2], v[0], v[1], 0.0, 9.81]
        return x0, ref

    def step(self, t: float, st: RobotState) -> ControlOutput:
        plan, progress, spec = self.programme.leg_phase(t)
        gait = self.programme.segment(t).name
        cmd = self.programme.command(t)
        height = spec.body_height or self.cfg.mpc.body_height
        clearance = spec.swing_height or self.cfg.swing.height
        rot = quat_to_matrix(st.quat)
        rpy = rpy_of(st.quat)
        feet_b, jac = self.legs.feet_and_jacobians(st.q)
        feet_w = st.pos + feet_b @ rot.T
        stance = plan | (~plan & (progress > self.cfg.swing.early_contact) & st.touching)
        if self._step % self.solve_every == 0:
            com = st.pos + rot @ self.com_offset
            x0, ref = self._reference(st, com, rpy, cmd, height)
            table = self.programme.contact_table(t, self.cfg.mpc.horizon, self.cfg.mpc.dt)
            table[0] = stance
            self._forces = self.mpc.solve(x0, ref, feet_w - com, table)
        self._step += 1
        c0, s0 = np.cos(rpy[2]), np.sin(rpy[2])
        if self._goal is not None:
            self._goal += self.dt * np.array([c0 * cmd[0] - s0 * cmd[1], s0 * cmd[0] + c0 * cmd[1], cmd[2]])

        tau = np.zeros(12)
        t_swing = self.programme.swing_time(spec)
        t_stance = self.programme.stance_time(spec)
        yaw = rpy[2]
        c, s = np.cos(yaw), np.sin(yaw)
        ryaw = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        cmd_w = ryaw @ np.array([cmd[0], cmd[1], 0.0])
        vel_h = np.array([st.vel[0], st.vel[1], 0.0])
        for i in range(4):
            js = slice(3 * i, 3 * i + 3)
            if stance[i]:
                if self._swing.active[i] or self._swing.anchor is None:
                    if self._swing.anchor is None:
                        self._swing.anchor = feet_w.copy()
                    self._swing.anchor[i] = feet_w[i]
                # torque-controlled stance legs have an unobserved internal mode: the feet can slide
                # apart (splay) under lateral forces the MPC balances only globally; a horizontal
                # spring-damper about the touchdown point holds them
                v_foot = st.vel + np.cross(st.omega, feet_w[i] - st.pos) + rot @ (jac[i] @ st.dq[js])
                hold = self.cfg.swing.hold_kp * (self._swing.anchor[i] - feet_w[i]) - self.cfg.swing.hold_kd * v_foot
                hold[2] = 0.0
                f_b = rot.T @ (-self._forces[i] + hold)
                tau[js] = jac[i].T @ f_b - self.cfg.swing.stance_kd * st.dq[js]
                self._swing.active[i] = False
                continue
            if not self._swing.active[i]:
                self._swing.start[i] = feet_w[i]
                self._swing.active[i] = True
            offset_w = ryaw @ self.nominal_xy[i]
            hip_w = np.array([st.pos[0], st.pos[1], 0.0]) + offset_w
            target = raibert_target(hip_w, vel_h, cmd_w, cmd[2], offset_w, (1 - progress[i]) * t_swing, t_stance,
                                    self.cfg.swing, self.ground_z - 0.004, height)
            p_des, v_des = swing_point(self._swing.start[i], target, progress[i], clearance, t_swing)
            e_b = rot.T @ (p_des - feet_w[i])
            v_rel = v_des - st.vel - np.cross(st.omega, feet_w[i] - st.pos)
            dq_des = damped_solve(jac[i], rot.T @ v_rel)
            tau[js] = self.cfg.swing.kp * damped_solve(jac[i], e_b) + self.cfg.swing.kd * (dq_des - st.dq[js])
        if st.tau_gravity is not None:
            tau = tau + st.tau_gravity
        tau = np.clip(tau, -self.limits, self.limits)
        self._stance_prev = stance
        return ControlOutput(tau, stance, self._forces.copy(), feet_w, cmd, gait)
