"""The evaluation's walks: Tiangou under a deployed policy, Go1 under the MPC, on the same joystick commands.

**Tiangou** runs through the deployment path itself: the policy bundle is pushed to the robot-side
agent (:class:`tiangou.deploy.agent.RobotAgent`: its observation, reference playback and safety
layer), which drives the simulated robot (:class:`tiangou.deploy.sim_robot.SimRobot`) over LCM;
the joystick's ``rc_command`` messages carry each segment's command, scaled as the agent scales
the sticks (``deploy.agent.joystick``). With ``transport="lockstep"`` both programs share one
``memq://`` LCM and advance with the simulation (repeatable, faster than real time); with
``"lcm"`` they talk over the deploy section's ``lcm_url`` in real time, the agent in a thread of
its own.

Disturbances (:class:`Conditions`): a payload on the trunk from the start or from a given time
(Fig. 17's loading), a lateral push, ground friction, a trunk mass multiplier.

**Go1** runs the platform's convex MPC (:func:`tiangou.go1.simulate.simulate_go1`) through one gait
per segment: Trot for a forward command, Backward Trot backward, Turn Left/Right for a turn (with
no forward component), Stand for zero, each at the segment's command. Each gait runs whole cycles,
so Go1's segments end up to a cycle later than the sequence's; its trace labels each row with the
segment it was in, and its figures are read on those times.

Both return a trace at 50 Hz (:data:`TRACE_COLUMNS`): ``t`` [s] from the first segment's start
(negative during a standing start), the segment and its command, the achieved forward/lateral
speed in the heading frame [m/s] and yaw rate [rad/s], roll/pitch/yaw [rad] (yaw unwrapped), base
position [m], the chosen joint's angle [rad], velocity [rad/s] and torque [N·m], and ``fallen``.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from tiangou.deploy.joystick import Segment, segment_at
from tiangou.errors import ConfigError
from tiangou.evaluate.config import CommandSegment

if TYPE_CHECKING:
    from tiangou.deploy.agent import RobotAgent
    from tiangou.deploy.config import DeployConfig, JoystickConfig
    from tiangou.deploy.push import PushResult
    from tiangou.deploy.sim_robot import SimRobot, SimRobotConfig
    from tiangou.go1.config import GaitsConfig, GaitSpec
    from tiangou.render.track import PoseRecorder, Track
    from tiangou.robots.spec import RobotSpec

TRACE_COLUMNS = ["t", "segment", "cmd_vx", "cmd_yaw_rate", "vx", "vy", "yaw_rate", "roll", "pitch", "yaw",
                 "x", "y", "height", "joint_q", "joint_dq", "joint_tau", "fallen", "mode", "clip", "payload_kg"]
RECORD_HZ = 50.0


@dataclass(frozen=True)
class Conditions:
    """What the simulated robot meets; all off by default."""

    payload_kg: float = 0.0
    payload_at_s: float | None = None   #: None: carried from the start; else put on at this time of the sequence [s]
    tell_agent_payload: bool = False    #: the agent's gravity offset includes the payload (an operator who knows it)
    friction: float = 1.0
    mass_scale: float = 1.0
    push_newtons: float = 0.0           #: lateral (+y of the base) push at the trunk
    push_at_s: float = 0.0
    push_duration_s: float = 0.0


def joystick_command(action: str, seconds: float, joystick: JoystickConfig) -> CommandSegment:
    """A full-stick joystick ``action`` (forward, backward, left, right, stand) held for ``seconds``, named after
    the action, as the agent scales the stick (``deploy.agent.joystick``)."""
    vx = {"forward": joystick.max_forward, "backward": -joystick.max_backward}.get(action, 0.0)
    yaw_rate = {"left": joystick.max_yaw_rate, "right": -joystick.max_yaw_rate}.get(action, 0.0)
    return CommandSegment(name=action, seconds=seconds, vx=vx, yaw_rate=yaw_rate)


def joystick_segments(segments: list[CommandSegment], joystick: JoystickConfig) -> list[Segment]:
    """Each command segment as the joystick script segment that produces it through the agent's stick scaling."""
    out = []
    for s in segments:
        kind = s.kind
        full = {"forward": joystick.max_forward, "backward": joystick.max_backward, "left": joystick.max_yaw_rate,
                "right": joystick.max_yaw_rate, "stand": 1.0}[kind]
        value = {"forward": s.vx, "backward": -s.vx, "left": s.yaw_rate, "right": -s.yaw_rate, "stand": 0.0}[kind]
        stick = value / full
        if stick > 1 + 1e-9:
            raise ConfigError(f"evaluate.sequence segment {s.name!r}: command {value} exceeds the full-stick "
                              f"{kind} command {full} (deploy.agent.joystick)")
        out.append(Segment(s.seconds, kind, float(min(stick, 1.0)) if kind != "stand" else 1.0))
    return out


class _Recorder:
    """Trace rows from the simulated Tiangou's worlds, on the state its last step read (it reads the state
    each step it publishes, every step here)."""

    def __init__(self, sim: SimRobot, joint: int):
        self.sim, self.joint = sim, joint
        self.rows: list[list[Any]] = []
        self._yaw_prev: float | None = None
        self._yaw_acc = 0.0

    def record(self, t: float, seg: CommandSegment | None, mode: str, clip: str, payload: float) -> bool:
        """Append a row; whether the robot has fallen."""
        from tiangou.transforms import rpy_of

        w = self.sim.worlds
        roll, pitch, yaw = rpy_of(w.quat[0])
        if self._yaw_prev is not None:
            self._yaw_acc += (yaw - self._yaw_prev + np.pi) % (2 * np.pi) - np.pi
        else:
            self._yaw_acc = yaw
        self._yaw_prev = yaw
        c, s = np.cos(yaw), np.sin(yaw)
        v = w.lin_vel[0]
        j = self.joint
        self.rows.append([t, seg.name if seg else "start", seg.vx if seg else 0.0, seg.yaw_rate if seg else 0.0,
                          c * v[0] + s * v[1], -s * v[0] + c * v[1], float(w.ang_vel[0, 2]), roll, pitch,
                          self._yaw_acc, w.pos[0, 0], w.pos[0, 1], w.pos[0, 2], w.q[0, j], w.dq[0, j],
                          w.tau[0, j], fallen := self.sim.fallen(read=False), mode, clip, payload])
        return fallen

    def frame(self) -> pd.DataFrame:
        return pd.DataFrame(self.rows, columns=TRACE_COLUMNS)


def _joint_index(spec: RobotSpec, name: str) -> int:
    if name not in spec.joint_names:
        raise ConfigError(f"evaluate.joints: robot {spec.name!r} has no joint {name!r} (joints: {', '.join(spec.joint_names)})")
    return spec.joint_names.index(name)


def run_tiangou(bundle: bytes, deploy_cfg: DeployConfig, segments: list[CommandSegment],
                conditions: Conditions | None = None, start_s: float = 3.0, joint: str = "FR_extension_joint",
                transport: str = "lockstep", spec: RobotSpec | None = None, backend: str = "pybullet",
                poses: PoseRecorder | None = None) -> pd.DataFrame:
    """Push ``bundle`` to the agent and walk the simulated Tiangou through ``segments`` (module docstring).

    ``poses``: a :class:`tiangou.render.track.PoseRecorder` that samples the robot (and the agent's
    reference, as its ghost) for a video; it only reads the state each step already read.

    A fall ends the walk (the trace stops there, its last row ``fallen``). ``df.attrs``: ``fell_at`` (None
    if it did not fall), ``wall_s``, ``transport``, ``conditions``, ``backend`` (the simulator the robot
    ran in, :mod:`tiangou.sim.backends`).
    """
    from tiangou.deploy.sim_robot import SimRobotConfig
    from tiangou.robots.spec import load_robot

    c = conditions or Conditions()
    spec = spec or load_robot(deploy_cfg.agent.robot)
    j = _joint_index(spec, joint)
    if c.tell_agent_payload and c.payload_kg:
        deploy_cfg = deploy_cfg.model_copy(update={"agent": deploy_cfg.agent.model_copy(update={"payload_kg": c.payload_kg})})
    carried = c.payload_kg if c.payload_at_s is None else 0.0
    sim_cfg = SimRobotConfig(friction=c.friction, payload_kg=carried, record_every=10 ** 9, backend=backend)
    key = bytes(32)
    script = joystick_segments(segments, deploy_cfg.agent.joystick)
    stop_switch = deploy_cfg.agent.joystick.stop_switch
    wall0 = time.perf_counter()
    link = _Link(deploy_cfg, key, spec, sim_cfg, transport)
    try:
        sim = link.sim
        w = sim.worlds
        base0 = w.base_mass0 * c.mass_scale
        w.set_dynamics(0, c.friction, base0 + carried)
        result = link.push(bundle)
        if not result.accepted:
            raise ConfigError(f"the robot agent refused the policy: {result.reason}")
        rec = _Recorder(sim, j)
        dt = sim.cfg.sim_dt
        every = int(round(1.0 / (RECORD_HZ * dt)))
        rc_every = 25
        total = start_s + sum(s.seconds for s in segments)
        steps = int(round(total / dt))
        payload_now = carried
        fell_at = None
        from tiangou.deploy.wire import RC_COMMAND

        messages = [s.message(stop_switch).encode() for s in script]
        stand = Segment(1.0, "stand").message(stop_switch).encode()
        last: CommandSegment | None = None
        for n in range(steps):
            t = n * dt - start_s
            seg = segment_at(segments, t) if t >= 0 else None
            if n % rc_every == 0 or seg is not last:  # and at each segment's start: a switch lands where it is set
                link.publish(RC_COMMAND, messages[segments.index(seg)] if seg is not None else stand)
            last = seg
            if c.payload_at_s is not None and payload_now == 0.0 and t >= c.payload_at_s:
                payload_now = c.payload_kg
                w.set_dynamics(0, c.friction, base0 + payload_now)
            if c.push_newtons and c.push_at_s <= t < c.push_at_s + c.push_duration_s:
                rot = w.rot[0]
                force = rot @ np.array([0.0, c.push_newtons, 0.0])
                w.push_base(0, force, w.pos[0])
            link.step()  # the robot publishes its state every step: the worlds' state is this step's
            if poses is not None:
                poses.maybe_record(t, w, (seg.vx, seg.yaw_rate) if seg else (0.0, 0.0),
                                   _caption(seg, payload_now, c, t), ghost=lambda: _reference_pose(link.agent))
            if n % every == 0:
                agent = link.agent
                clip = agent.player.current.name if agent.player is not None else ""
                if rec.record(round(t, 6), seg, agent.mode, clip, payload_now):
                    fell_at = t
                    break
    finally:
        link.close()
    df = rec.frame()
    df.attrs.update({"fell_at": fell_at, "wall_s": time.perf_counter() - wall0, "transport": transport,
                     "conditions": c.__dict__, "robot": spec.name, "joint": joint, "backend": backend})
    return df


def _caption(seg: CommandSegment | None, payload: float, c: Conditions, t: float) -> str:
    text = seg.name if seg else "standing start"
    if payload:
        text += f", {payload:g} kg on"
    if c.push_newtons and c.push_at_s <= t < c.push_at_s + c.push_duration_s:
        text += f", push {c.push_newtons:g} N"
    return text


def _reference_pose(agent: RobotAgent) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The agent's reference now (base position [m], quaternion (x, y, z, w), joint angles [rad]): where its
    player has anchored the clip, at the clip's height, heading only; None before the policy runs."""
    player = getattr(agent, "player", None)
    if player is None or getattr(player, "world", None) is None or agent.mode != "policy":
        return None
    (xy, yaw), clip = player.world, player.current
    z = float(clip.root_pos[player.frame % len(clip.root_pos), 2])
    return (np.array([xy[0], xy[1], z]), np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)]),
            np.asarray(player.q_target(), dtype=float))


class _Link:
    """The agent and the simulated robot, on one memq:// LCM in lockstep or over the deploy lcm_url in real time."""

    def __init__(self, cfg: DeployConfig, key: bytes, spec: RobotSpec, sim_cfg: SimRobotConfig, transport: str):
        self.transport, self.cfg, self.key = transport, cfg, key
        if transport == "lockstep":
            from tiangou.deploy.lockstep import Lockstep

            self.ls = Lockstep(cfg, key, spec, sim_cfg)
            self.sim, self.agent, self.lc = self.ls.sim, self.ls.agent, self.ls.lc
        elif transport == "lcm":
            from tiangou.deploy.agent import RobotAgent
            from tiangou.deploy.sim_robot import SimRobot
            from tiangou.deploy.wire import JointMap, open_lcm

            self.lc = open_lcm(cfg.lcm_url)
            self.lc_agent = open_lcm(cfg.lcm_url)
            self.sim = SimRobot(self.lc, spec, sim_cfg, JointMap.from_config(cfg.wire))
            self.agent = RobotAgent(self.lc_agent, cfg, key, spec)
            self._stop = threading.Event()
            self._thread = threading.Thread(target=self.agent.run, kwargs={"should_stop": self._stop.is_set},
                                            daemon=True)
            self._thread.start()
            self._t0: float | None = None
            self._n = 0
        else:
            raise ConfigError(f"evaluate.transport must be 'lockstep' or 'lcm', got {transport!r}")

    def push(self, data: bytes) -> PushResult:
        from tiangou.deploy.bundle import bundle_info
        from tiangou.deploy.push import Pusher, make_manifest
        from tiangou.deploy.wire import drain

        if self.transport == "lockstep":
            return self.ls.push(data, "evaluation")
        manifest = make_manifest(data, self.key, "evaluation", 1, "", bundle_info(data)["layout"], self.cfg.chunk_size)

        def pump(timeout: float) -> None:  # keep the robot's state flowing while the push runs
            end = time.monotonic() + max(timeout, 0.002)
            while time.monotonic() < end:
                drain(self.lc)
                self.sim.step(1)
                time.sleep(self.sim.cfg.sim_dt)

        return Pusher(self.lc, 2.0, 2.0, 3, pump=pump).push(manifest, data)

    def publish(self, channel: str, payload: bytes) -> None:
        self.lc.publish(channel, payload)

    def step(self) -> None:
        if self.transport == "lockstep":
            self.sim.step(1)
            self.ls.pump()
            return
        from tiangou.deploy.wire import drain

        if self._t0 is None:
            self._t0 = time.monotonic()
        drain(self.lc)
        self.sim.step(1)
        self._n += 1
        ahead = self._t0 + self._n * self.sim.cfg.sim_dt - time.monotonic()
        if ahead > 0:
            time.sleep(ahead)

    def close(self) -> None:
        if self.transport == "lockstep":
            self.ls.close()
            return
        self._stop.set()
        self._thread.join(timeout=5.0)
        self.agent.close()
        self.sim.close()


def _go1_gait(seg: CommandSegment, gaits: GaitsConfig) -> GaitSpec:
    base = {"forward": "Trot", "backward": "Backward Trot", "left": "Turn Left", "right": "Turn Right",
            "stand": "Stand"}[seg.kind]
    spec = gaits.gaits[base]
    return spec.model_copy(update={"vx": seg.vx, "yaw_rate": seg.yaw_rate, "seconds": seg.seconds})


def run_go1(segments: list[CommandSegment], gaits_cfg: GaitsConfig, joint: str = "FR_hip_joint",
            poses: list[Track] | None = None) -> pd.DataFrame:
    """Go1 under the MPC through ``segments`` (module docstring); the same trace columns as :func:`run_tiangou`.
    ``poses``: a list the walk's :class:`tiangou.render.track.Track` is appended to (for a video).

    A fall ends the trace (``fallen`` on its last row, ``attrs["fell_at"]``).
    """
    from tiangou.go1.simulate import Fell, simulate_go1
    from tiangou.motion import go1_log as S
    from tiangou.robots.spec import load_robot
    from tiangou.transforms import rpy_of

    spec = load_robot("go1")
    j = _joint_index(spec, joint)
    names = [f"eval:{s.name}" for s in segments]
    gaits = dict(gaits_cfg.gaits)
    for name, seg in zip(names, segments, strict=True):
        gaits[name] = _go1_gait(seg, gaits_cfg)
    cfg = gaits_cfg.model_copy(update={"gaits": gaits, "sequence": names, "seconds": None})
    wall0 = time.perf_counter()
    try:
        df = simulate_go1(names, None, cfg)
        fell_at = None
    except Fell as e:
        df, fell_at = e.args[1], None
        fell_at = float(df["t"].iloc[-1])
    starts = {name: (start, end) for name, start, end in df.attrs.get("segments", [])}
    t0 = starts[names[0]][0] if names[0] in starts else cfg.start_stand_s
    if poses is not None:
        from tiangou.render.track import go1_log_track

        track = go1_log_track(df, t0)
        by_name = {n: s.name for n, s in zip(names, segments, strict=True)}
        track.caption = [f"Go1 (MPC) {by_name.get(g, 'standing start')}" for g in df["gait"]]
        poses.append(track)
    every = max(1, int(round(cfg.physics.log_hz / RECORD_HZ)))
    df = df.iloc[::every].reset_index(drop=True)
    quat = df[["imu_qx", "imu_qy", "imu_qz", "imu_qw"]].to_numpy()
    rpy = rpy_of(quat)
    yaw = np.unwrap(rpy[:, 2])
    vel = df[S.BASE_VEL].to_numpy()
    c, s = np.cos(yaw), np.sin(yaw)
    by_gait = {n: seg for n, seg in zip(names, segments, strict=True)}
    seg_of = [by_gait.get(g) for g in df["gait"]]
    jn = S.Q[j].removeprefix("q_")
    out = pd.DataFrame({
        "t": df["t"].to_numpy() - t0, "segment": [sg.name if sg else "start" for sg in seg_of],
        "cmd_vx": [sg.vx if sg else 0.0 for sg in seg_of], "cmd_yaw_rate": [sg.yaw_rate if sg else 0.0 for sg in seg_of],
        "vx": c * vel[:, 0] + s * vel[:, 1], "vy": -s * vel[:, 0] + c * vel[:, 1],
        "yaw_rate": np.gradient(yaw, df["t"].to_numpy()) if len(df) > 1 else np.zeros(len(df)),
        "roll": rpy[:, 0], "pitch": rpy[:, 1], "yaw": yaw, "x": df["base_x"], "y": df["base_y"], "height": df["base_z"],
        "joint_q": df[f"q_{jn}"], "joint_dq": df[f"dq_{jn}"], "joint_tau": df[f"tau_{jn}"],
        "fallen": False, "mode": "mpc", "clip": df["gait"], "payload_kg": 0.0})
    if fell_at is not None and len(out):
        out.loc[out.index[-1], "fallen"] = True
    out = out[TRACE_COLUMNS].reset_index(drop=True)
    out.attrs = {"fell_at": None if fell_at is None else fell_at - t0, "wall_s": time.perf_counter() - wall0,
                 "transport": "mpc", "robot": "go1", "joint": joint}
    return out
