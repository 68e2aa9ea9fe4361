"""A simulated Tiangou that speaks the robot link exactly as walk-these-ways' ``lcm_position`` bridge does.

PyBullet at 500 Hz (the training env's physics: :class:`tiangou.sim.worlds.BulletWorlds`, plane, friction,
torque-mode joints), or MuJoCo with ``backend="mujoco"`` (the same robot through the backend seam of
:mod:`tiangou.sim.backends`, joints driven by motors: a sim-to-sim check of the whole robot link). Every physics step applies the latest ``pd_plustau_targets`` command as the
bridge does on hardware,

    τ = clip(kp (q_des − q) + kd (qd_des − qd) + tau_ff, ±torque_limit)

(``torque_limit``: the robot's peak joint torques, ``torque_limits`` in ``conf/robots/<robot>.yaml``, unless
:class:`SimRobotConfig` sets one; the robot's command limits, :attr:`~tiangou.robots.spec.RobotSpec.safety`,
derive from the same figures),

and every ``publish_every`` steps it publishes ``leg_control_data`` (q, qd, tau_est in the wire's joint
order) and ``state_estimator_data`` (the simulator's base pose and velocities, contacts). Until the first
command it holds its standing pose under its own PD (``hold_until_command``: a robot stood up on its
stand before a controller attaches; off, it damps and sinks to the ground); when commands stop for
``command_timeout_s`` it damps (kp 0, kd ``damping_kd``), as a bridge whose controller went away. ``payload_kg`` is added to the trunk (the paper's load test).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tiangou.deploy.lcm_types import leg_control_data_lcmt, pd_tau_targets_lcmt, state_estimator_lcmt
from tiangou.deploy.wire import LEG_CONTROL, PD_TARGETS, STATE_ESTIMATOR, JointMap, decode_pd, drain, now_us
from tiangou.robots.kinematics import Kinematics
from tiangou.robots.spec import RobotSpec, load_robot
from tiangou.transforms import rpy_of, yaw_of


@dataclass
class SimRobotConfig:
    sim_dt: float = 0.002
    torque_limit: float | None = None  # the servos' clamp [N·m]; None: the robot's peak joint torques
    friction: float = 1.0
    payload_kg: float = 0.0
    publish_every: int = 1          # physics steps per state message (1: 500 Hz, as the bridge)
    damping_kd: float = 2.0
    command_timeout_s: float = 0.25
    record_every: int = 10          # physics steps per recorded sample (50 Hz)
    hold_until_command: bool = True  # stand under the robot's own PD until the first command arrives
    backend: str = "pybullet"       # the simulator (tiangou.sim.backends): pybullet or mujoco


@dataclass
class Sample:
    t: float
    pos: list[float]
    yaw: float
    lin_vel: list[float]
    yaw_rate: float
    mode: str


@dataclass
class SimRobot:
    """See the module docstring. ``lc``: an ``lcm.LCM``."""

    lc: Any
    spec: RobotSpec | None = None
    cfg: SimRobotConfig = field(default_factory=SimRobotConfig)
    joints: JointMap = field(default_factory=JointMap)

    def __post_init__(self) -> None:
        from tiangou.sim.backends import make_worlds

        self.spec = self.spec or load_robot("tiangou")
        c = self.cfg
        #: the clamp on every joint's torque [N·m] (12,): the bridge's, at the robot's peak torques
        self.torque_limit = np.broadcast_to(self.spec.torque_limits if c.torque_limit is None
                                            else np.asarray(c.torque_limit, dtype=float), (12,)).copy()
        self.worlds = make_worlds(c.backend, self.spec, 1, c.sim_dt, 0.0, 0.0, self.torque_limit)
        self.worlds.set_dynamics(0, c.friction, self.worlds.base_mass0 + c.payload_kg)
        z = Kinematics(self.spec).standing_height() + 0.002
        q0 = self.spec.default_q
        self.worlds.reset(0, q0, np.zeros(12), np.array([0.0, 0.0, z]), np.array([0.0, 0.0, 0.0, 1.0]),
                          np.zeros(3), np.zeros(3))
        self.worlds.read_state()
        from tiangou.robots.stand import hold_targets

        self._hold = hold_targets(self.spec, self.worlds.total_mass(0))
        self.t = 0.0
        self.steps = 0
        self.target: dict[str, np.ndarray] | None = None
        self._t_cmd: float | None = None
        self.commands = 0
        self.publishing = True  # False: a dead link (the agent's watchdog must trip)
        self.samples: list[Sample] = []
        self._prev_vel = np.zeros(3)
        self._sub = self.lc.subscribe(PD_TARGETS, self._on_pd)
        self._log: Any = None

    def record(self, path: str) -> None:
        """Write every state message this robot publishes to an ``lcm-logger`` file at ``path`` (what
        ``lcm-logger`` on the robot would record; ``tiangou ingest`` reads it back as a source)."""
        import lcm

        self._log = lcm.EventLog(str(path), "w", overwrite=True)

    def _on_pd(self, _channel: str, data: bytes) -> None:
        cmd = decode_pd(pd_tau_targets_lcmt.decode(data), self.joints)
        if all(np.all(np.isfinite(v)) for v in cmd.values()):
            self.target = cmd
            self._t_cmd = self.t
            self.commands += 1

    @property
    def mode(self) -> str:
        if self.target is None and self.cfg.hold_until_command:
            return "hold"
        if self.target is None or self._t_cmd is None or self.t - self._t_cmd > self.cfg.command_timeout_s:
            return "damping"
        return "damping" if np.all(self.target["kp"] == 0) else "pd"

    def step(self, n: int = 1) -> None:
        """``n`` physics steps, publishing and recording on their schedules."""
        w, c, spec = self.worlds, self.cfg, self.spec
        assert spec is not None, "set in __post_init__"
        for _ in range(n):
            w.read_joints()
            q, dq = w.q[0], w.dq[0]
            mode = self.mode
            if mode == "damping":
                tau = -c.damping_kd * dq
            elif mode == "hold":
                tau = spec.kp * (self._hold - q) - spec.kd * dq
            else:
                g = self.target
                assert g is not None, "mode 'pd' only with a received target"
                tau = g["kp"] * (g["q_des"] - q) + g["kd"] * (g["qd_des"] - dq) + g["tau_ff"]
            w.step_torque(tau[None, :])  # clamped to ±torque_limit, kept in w.tau
            self.t += c.sim_dt
            self.steps += 1
            publish = self.publishing and self.steps % c.publish_every == 0
            record = self.steps % c.record_every == 0
            if publish or record:
                w.read_state()  # once for both
            if publish:
                self._publish()
            if record:
                self._record()

    def _publish(self) -> None:
        """The state messages of the simulator state last read (``worlds.read_state``)."""
        w = self.worlds
        q, dq = w.q[0], w.dq[0]
        leg = leg_control_data_lcmt()
        leg.q, leg.qd = self.joints.to_wire(q).tolist(), self.joints.to_wire(dq).tolist()
        leg.p, leg.v = [0.0] * 12, [0.0] * 12
        leg.tau_est = self.joints.to_wire(w.tau[0]).tolist()
        leg.timestamp_us, leg.id, leg.robot_id = now_us(), self.steps, 0
        pos, quat, vel, ang = w.pos[0], w.quat[0], w.lin_vel[0], w.ang_vel[0]
        rot = w.rot[0]
        acc = (vel - self._prev_vel) / (self.cfg.sim_dt * self.cfg.publish_every)
        self._prev_vel = vel.copy()
        se = state_estimator_lcmt()
        se.p, se.vWorld, se.vBody = pos.tolist(), vel.tolist(), (rot.T @ vel).tolist()
        se.rpy = rpy_of(quat).tolist()
        se.omegaBody, se.omegaWorld = (rot.T @ ang).tolist(), ang.tolist()
        se.quat = [float(quat[3]), float(quat[0]), float(quat[1]), float(quat[2])]
        se.contact_estimate = w.foot_contact[0].astype(float).tolist()
        se.aWorld = (acc + np.array([0.0, 0.0, 9.81])).tolist()
        se.aBody = (rot.T @ (acc + np.array([0.0, 0.0, 9.81]))).tolist()
        se.timestamp_us, se.id, se.robot_id = now_us(), self.steps, 0
        for channel, payload in ((STATE_ESTIMATOR, se.encode()), (LEG_CONTROL, leg.encode())):
            self.lc.publish(channel, payload)
            if self._log is not None:
                self._log.write_event(int(round(self.t * 1e6)), channel, payload)

    def _record(self) -> None:
        w = self.worlds
        self.samples.append(Sample(round(self.t, 6), w.pos[0].tolist(), float(yaw_of(w.quat[0])),
                                   w.lin_vel[0].tolist(), float(w.ang_vel[0, 2]), self.mode))

    def fallen(self, read: bool = True) -> bool:
        """Base below half the standing height, or tilted past 60° (``read=False``: on the state last read)."""
        w = self.worlds
        if read:
            w.read_state()
        tilt = np.arccos(np.clip(w.rot[0, 2, 2], -1, 1))
        return bool(w.pos[0, 2] < 0.25 or tilt > np.pi / 3)

    def run(self, seconds: float, handle: bool = True, should_stop=None) -> None:
        """Real time: one physics step per ``sim_dt`` of wall clock, handling LCM between steps."""
        t_wall0, t_sim0 = time.monotonic(), self.t
        while self.t - t_sim0 < seconds and not (should_stop and should_stop()):
            if handle:
                drain(self.lc)
            self.step(1)
            ahead = (self.t - t_sim0) - (time.monotonic() - t_wall0)
            if ahead > 0:
                time.sleep(ahead)

    def report(self) -> dict[str, Any]:
        """Samples and a summary (displacement, heading change, final height, fallen)."""
        s = self.samples
        out: dict[str, Any] = {"seconds": self.t, "commands": self.commands, "fallen": self.fallen(),
                               "payload_kg": self.cfg.payload_kg, "samples": [x.__dict__ for x in s]}
        if s:
            out["displacement"] = (np.array(s[-1].pos) - np.array(s[0].pos)).tolist()
            out["final_height"] = s[-1].pos[2]
        return out

    def close(self) -> None:
        if self._log is not None:
            self._log.close()
            self._log = None
        self.lc.unsubscribe(self._sub)
        self.worlds.close()
