"""The robot-side agent (``tiangou robot-agent``): policy pushes in, 50 Hz PD targets out, safely.

One thread runs everything (:meth:`RobotAgent.run`): it handles LCM for ``wake_s`` (and every message
queued by then), then checks the watchdog and, when a control period has passed, runs
:meth:`RobotAgent.tick`. A push is verified and loaded inside that loop
(:class:`~tiangou.deploy.push.PushReceiver`) and swapped in at the start of the next tick, so a tick never
sees half a policy.

Modes, in order of precedence:

- ``waiting``: no complete state yet (nothing is sent);
- ``damping``: the watchdog (no state for ``watchdog_s``), the stop switch, a non-finite state, or the
  safety layer; a non-finite policy output is a *fault* that latches damping until a new policy is
  pushed or the stop switch is pressed;
- ``ramp``: from the measured pose to the default pose (the bundle's ``stand_q`` when its clips were retargeted
  to a raised posture) (+ gravity offset) over ``ramp_s``, after
  start-up and after every damping spell;
- ``policy``: latest state → the training env's observation (:func:`tiangou.sim.observations.fill_observations`,
  the same function; for a policy with a history window, the last H of them, refilled with the
  current one whenever the policy takes over, as at an episode start in training) → policy → :func:`tiangou.sim.actions.action_targets` (the same function) →
  safety layer → ``pd_tau_targets_lcmt`` with the training PD gains;
- ``hold``: the default pose, when no policy has been pushed yet.

The velocity command comes from the joystick (``rc_command``; zero after ``joystick.timeout_s``
without a message); it selects the reference clip (:mod:`tiangou.deploy.reference`). The observation's
command is that clip's reference velocity (``command_source: clip``, the default: what the policy saw
in training) or the stick's velocity itself (``command_source: joystick``).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from tiangou.deploy.bundle import Bundle, read_bundle
from tiangou.deploy.config import DeployConfig
from tiangou.deploy.fit import check_limits, misfit
from tiangou.deploy.layout import PolicyLayout
from tiangou.deploy.lcm_types import (
    leg_control_data_lcmt,
    policy_chunk_lcmt,
    policy_commit_lcmt,
    policy_manifest_lcmt,
    rc_command_lcmt,
    state_estimator_lcmt,
)
from tiangou.deploy.link import LinkStats
from tiangou.deploy.push import ACK, CHUNK, COMMIT, MANIFEST, PushReceiver
from tiangou.deploy.reference import ReferencePlayer
from tiangou.deploy.safety import Command, SafetyLayer
from tiangou.deploy.wire import (
    LEG_CONTROL,
    PD_TARGETS,
    RC_COMMAND,
    STATE_ESTIMATOR,
    JointMap,
    RobotState,
    apply_leg_control,
    apply_state_estimator,
    pd_message,
)
from tiangou.errors import DeployError
from tiangou.paths import atomic_write
from tiangou.robots.spec import RobotSpec, load_robot
from tiangou.sim.actions import action_targets
from tiangou.sim.history import ObsHistory
from tiangou.sim.observations import critic_size, fill_observations
from tiangou.transforms import quat_to_matrix, yaw_of

#: the most queued messages one turn of the loop handles before it polls (2 s of the bridge's 1000 messages/s)
MAX_BATCH = 2000


class RobotAgent:
    """See the module docstring. ``lc``: an ``lcm.LCM``; ``key``: the shared HMAC key;
    ``clock``: seconds, monotonic (a test may pass simulated time)."""

    def __init__(self, lc: Any, cfg: DeployConfig, key: bytes, spec: RobotSpec | None = None,
                 clock: Callable[[], float] = time.monotonic, state_dir: str | Path | None = None):
        self.lc, self.cfg, self.acfg, self.clock = lc, cfg, cfg.agent, clock
        self.spec = spec or load_robot(cfg.agent.robot)
        self.joints = JointMap.from_config(cfg.wire)
        self.state = RobotState()
        self.dt = 1.0 / self.acfg.control_hz
        #: the command limits this agent enforces: the robot's (conf/robots/<robot>.yaml, safety), or deploy.agent's
        self.limits = self.acfg.limits(self.spec)
        self.safety = self._safety(self.acfg.kp or self.spec.kp,
                                   self.acfg.kd if self.acfg.kd is not None else self.spec.kd)
        self.bundle: Bundle | None = None
        self.manifest: policy_manifest_lcmt | None = None
        self._next: tuple[Bundle, policy_manifest_lcmt] | None = None
        self.player: ReferencePlayer | None = None
        self.mode = "waiting"
        self.reason = ""
        self.command_vel = np.zeros(3)
        self.stopped = False
        self.fault = ""  # a policy fault latches damping until a new policy or the stop switch
        self._t_rc: float | None = None
        self._ramp: tuple[float, np.ndarray] | None = None
        self._next_tick: float | None = None
        self._prev_action = np.zeros(12)
        self._obs = np.zeros((1, 1), dtype=np.float32)
        self._history: ObsHistory | None = None  # the policy's observation window (layout "history" > 1)
        self._ticks = 0  # ticks run; a policy tick that does not follow a policy tick starts a new window
        self._last_policy_tick = -2
        self._msg_id = 0
        self.sent = 0
        self.link = LinkStats()  # the state stream's health, for the agent's report
        self.started_at = clock()
        self.on_command: Callable[[Command, float], None] | None = None  # a hook for tests and the bench
        self.receiver = PushReceiver(key, self.check_layout, self.running, self._load,
                                     lambda ack: lc.publish(ACK, ack.encode()))
        # the runtime is imported now, not inside the first push: a first `import torch` takes seconds,
        # and the loop would miss the robot's state (the watchdog would trip) while it ran
        if cfg.runtime == "onnx":
            import onnxruntime  # noqa: F401
        else:
            import torch

            torch.set_num_threads(1)  # a 50 Hz MLP gains nothing from threads that compete with the loop
        self.gravity_offset = self._offset()  # τ_static / Kp (12,), recomputed when a policy swaps in
        self.state_dir = Path(state_dir) if state_dir else None
        self._subs = [
            lc.subscribe(LEG_CONTROL, self._on_leg), lc.subscribe(STATE_ESTIMATOR, self._on_base),
            lc.subscribe(RC_COMMAND, self._on_rc),
            lc.subscribe(MANIFEST, lambda _c, d: self.receiver.on_manifest(policy_manifest_lcmt.decode(d))),
            lc.subscribe(CHUNK, lambda _c, d: self.receiver.on_chunk(policy_chunk_lcmt.decode(d))),
            lc.subscribe(COMMIT, lambda _c, d: self.receiver.on_commit(policy_commit_lcmt.decode(d))),
        ]
        if self.state_dir is not None:
            self._restore()

    # -- configuration -----------------------------------------------------------------------------
    def _safety(self, kp: float, kd: float) -> SafetyLayer:
        a, lim = self.acfg, self.limits
        return SafetyLayer(self.spec.q_lower, self.spec.q_upper, kp, kd, lim.torque_limit, lim.max_target_rate,
                           self.dt, a.damping_kd)

    def check_limits(self, layout: PolicyLayout) -> None:
        """Refuse a policy trained under other command limits than this agent enforces
        (:func:`tiangou.deploy.fit.check_limits`)."""
        check_limits(layout, self.limits)

    def check_layout(self, layout: dict | PolicyLayout) -> str | None:
        """Why a policy's layout does not fit this robot (None when it does; :func:`tiangou.deploy.fit.misfit`)."""
        return misfit(layout, self.spec, self.dt, self.acfg.control_hz, self.limits)

    def running(self) -> tuple[str, int]:
        pending = self._next[1] if self._next else self.manifest
        return (pending.policy_id, int(pending.version)) if pending is not None else ("", 0)

    def _load(self, m: policy_manifest_lcmt, data: bytes, persist: bool = True) -> str | None:
        try:
            bundle = read_bundle(data, self.cfg.runtime, where=f"push {m.policy_id}")
        except DeployError as exc:
            return str(exc)
        if json.loads(m.layout_json) != bundle.info["layout"]:
            return "the bundle's deploy.json layout differs from the manifest's"
        self._next = (bundle, m)
        if persist and self.state_dir is not None:
            self._persist(m, data)
        return None

    # -- last good policy on disk --------------------------------------------------------------------
    def _persist(self, m: policy_manifest_lcmt, data: bytes) -> None:
        assert self.state_dir is not None, "persisting only with a state directory"
        for name, payload in (("current.zip", data), ("current.lcm", m.encode())):
            with atomic_write(self.state_dir / name) as tmp:
                tmp.write_bytes(payload)

    def _restore(self) -> None:
        assert self.state_dir is not None, "restoring only with a state directory"
        zpath, mpath = self.state_dir / "current.zip", self.state_dir / "current.lcm"
        if not (zpath.exists() and mpath.exists()):
            return
        m = policy_manifest_lcmt.decode(mpath.read_bytes())
        data = zpath.read_bytes()
        # the same checks as a push: a stored policy is trusted no more than one arriving
        bad = self.receiver.check_manifest(m) or self.receiver.check_data(m, data) or self._load(m, data, persist=False)
        if bad:
            self.reason = f"{zpath}: the stored policy does not verify ({bad}); starting without a policy"
            return
        self._swap()

    # -- LCM handlers ------------------------------------------------------------------------------
    def _on_leg(self, _channel: str, data: bytes) -> None:
        now = self.clock()
        apply_leg_control(self.state, leg_control_data_lcmt.decode(data), self.joints, now)
        self.link.arrived(now)

    def _on_base(self, _channel: str, data: bytes) -> None:
        apply_state_estimator(self.state, state_estimator_lcmt.decode(data), self.clock())

    def _on_rc(self, _channel: str, data: bytes) -> None:
        msg = rc_command_lcmt.decode(data)
        j = self.acfg.joystick
        dead = lambda v: 0.0 if abs(v) < j.deadband else float(v)  # noqa: E731
        fwd = dead(msg.left_stick[1])
        vx = fwd * (j.max_forward if fwd >= 0 else j.max_backward)
        yaw = -dead(msg.right_stick[0]) * j.max_yaw_rate
        vec = np.array([vx, 0.0, yaw])
        self.command_vel = vec if np.all(np.isfinite(vec)) else np.zeros(3)
        self.stopped = bool(getattr(msg, j.stop_switch, 0))
        self._t_rc = self.clock()

    # -- control -----------------------------------------------------------------------------------
    def _swap(self) -> None:
        if self._next is None:
            return
        self.bundle, self.manifest = self._next
        self._next = None
        self.fault = ""
        lay = self.bundle.layout
        self.safety = self._safety(self.acfg.kp or lay.kp, self.acfg.kd if self.acfg.kd is not None else lay.kd)
        self.player = ReferencePlayer(self.bundle.clips, lay.ref_horizon, self.acfg.yaw_weight,
                                      self.acfg.root_leash_m, self.acfg.yaw_leash_rad,
                                      round(self.acfg.reverse_via_stand_s * self.acfg.control_hz))
        self._obs = np.zeros((1, critic_size(len(lay.ref_horizon))), dtype=np.float32)
        self._prev_action = np.zeros(12)
        window = lay.history
        self._history = ObsHistory(1, lay.obs_dim, window) if window > 1 else None
        self._last_policy_tick = -2
        self.gravity_offset = self._offset()

    def _stand_q(self) -> np.ndarray:
        """The pose the ramp and the hold aim at: the bundle's ``stand_q`` (the raised posture its clips were
        retargeted to, :func:`tiangou.retarget.feasibility.stand_pose`), else the robot's default pose."""
        if self.bundle is not None and "stand_q" in self.bundle.info:
            return np.asarray(self.bundle.info["stand_q"], dtype=float)
        return self.spec.default_q

    def _offset(self) -> np.ndarray:
        """τ_static / Kp for the robot's mass plus the payload: the bundle's, or from the URDF before one."""
        if self.bundle is None:
            from tiangou.robots.stand import static_stand_torque
            from tiangou.robots.urdf_model import parse_urdf

            mass = parse_urdf(self.spec.urdf_path).total_mass + self.acfg.payload_kg
            return static_stand_torque(self.spec, mass) / self.safety.kp
        info = self.bundle.info
        if not self.bundle.layout.gravity_offset:
            return np.zeros(12)
        return np.asarray(info["unit_offset"]) * (info["mass_kg"] + self.acfg.payload_kg)

    def stale(self, now: float) -> bool:
        last = self.state.last_arrival()
        return last is not None and now - last > self.acfg.watchdog_s

    def _send(self, cmd: Command, now: float) -> Command:
        self._msg_id += 1
        self.lc.publish(PD_TARGETS, pd_message(cmd.q_des, cmd.kp, cmd.kd, self.joints, self._msg_id).encode())
        self.sent += 1
        if self.on_command is not None:
            self.on_command(cmd, now)
        return cmd

    def _damp(self, now: float, reason: str) -> Command:
        if self.mode != "damping":
            self.link.trips.append((now, reason))
        self.mode, self.reason = "damping", reason
        self._ramp = None
        if self.player is not None:
            self.player.world = None  # the policy restarts from where the robot will be
        q = self.state.q if self.state.complete else None
        return self._send(self.safety.damping(q, reason), now)

    def tick(self, now: float | None = None) -> Command | None:
        """One control step (call at ``control_hz``); returns what was sent (None while waiting)."""
        now = self.clock() if now is None else now
        self._ticks += 1
        self._swap()
        st = self.state
        if not st.complete:
            self.mode = "waiting"
            return None
        if self.stale(now):
            last = st.last_arrival()
            assert last is not None, "stale only with a last arrival"
            return self._damp(now, f"no state for {now - last:.3f} s")
        if self._t_rc is not None and now - self._t_rc > self.acfg.joystick.timeout_s:
            self.command_vel, self.stopped = np.zeros(3), False
        if self.stopped:
            self.fault = ""
            return self._damp(now, "stop switch")
        if self.fault:
            return self._damp(now, self.fault)
        if not (np.all(np.isfinite(st.q)) and np.all(np.isfinite(st.dq)) and np.all(np.isfinite(st.quat))):
            return self._damp(now, "non-finite state")
        offset = self.gravity_offset
        after_ramp = "policy" if self.bundle is not None else "hold"
        if self.mode in ("waiting", "damping"):
            self._ramp = (now, st.q.copy())
            self.mode = "ramp" if self.acfg.ramp_s > 0 else after_ramp
        if self.mode == "ramp":
            assert self._ramp is not None, "set on entering the ramp"
            t0, q0 = self._ramp
            s = min(1.0, (now - t0) / self.acfg.ramp_s)
            # the gravity offset from the first tick, as the env adds it to every target: a ramp that only
            # reached it at the end would let 80 kg sag into a crouch the knees cannot lift
            cmd = self.safety.command(q0 + (self._stand_q() - q0) * s + offset, st.q, st.dq)
            if cmd.mode == "damping":
                return self._damp(now, cmd.reason)
            if s >= 1.0:
                self.mode = after_ramp
            return self._send(cmd, now)
        self.mode = after_ramp  # a policy pushed while holding takes over at once
        if self.mode == "hold":
            cmd = self.safety.command(self._stand_q() + offset, st.q, st.dq)
        else:
            cmd = self._policy_command(st)
            if cmd.mode == "damping" and cmd.reason == "non-finite target":
                self.fault = "policy fault: non-finite output (latched until a new policy or the stop switch)"
                return self._damp(now, self.fault)
        if cmd.mode == "damping":
            return self._damp(now, cmd.reason)
        return self._send(cmd, now)

    def _policy_command(self, st: RobotState) -> Command:
        bundle, player = self.bundle, self.player
        assert bundle is not None and player is not None, "policy mode only with a bundle (and its player) swapped in"
        lay = bundle.layout
        player.set_command(self.command_vel, st.q)
        if not np.any(st.pos):  # the bridge estimates no position: track from where the robot is
            player.leash = 0.0
        cmd_obs = self.command_vel if self.acfg.command_source == "joystick" else None
        fixed, future = player.rows(st.pos, float(yaw_of(st.quat)), cmd_obs)
        fill_observations(self._obs, st.as_row()[None], quat_to_matrix(st.quat)[None],
                          (st.contact > 0.5)[None].astype(float), self._prev_action[None], fixed[None], future[None])
        obs = self._obs[:, :lay.obs_dim]
        if self._history is not None:  # the window restarts whenever the policy (re)takes over, as an episode does
            fresh = self._last_policy_tick != self._ticks - 1
            obs = self._history.reset(obs) if fresh else self._history.push(obs)
        self._last_policy_tick = self._ticks
        action = bundle.policy(obs[0])
        player.advance()
        a, target = action_targets(action, player.q_target(), lay.action_mode, lay.action_scale,
                                   lay.action_clip, self.spec.q_lower, self.spec.q_upper, self.gravity_offset)
        self._prev_action = a if np.all(np.isfinite(a)) else np.zeros(12)
        return self.safety.command(target, st.q, st.dq)

    def poll(self, now: float | None = None) -> Command | None:
        """The loop's work after each LCM wake: the watchdog at once, the control tick when due."""
        now = self.clock() if now is None else now
        if self._next_tick is None:
            self._next_tick = now
        if self.stale(now) and self.mode != "damping":
            return self.tick(now)  # damping goes out now, not at the next control period
        if now >= self._next_tick:
            self._next_tick += self.dt
            if self._next_tick < now:  # fell behind (a long load): do not burst
                self._next_tick = now + self.dt
            return self.tick(now)
        return None

    def run(self, seconds: float | None = None, should_stop: Callable[[], bool] | None = None) -> None:
        """The agent's loop (real time) for ``seconds`` (None: until ``should_stop()`` or Ctrl-C)."""
        end = None if seconds is None else self.clock() + seconds
        wake_ms = max(1, int(round(self.acfg.wake_s * 1000)))
        while (end is None or self.clock() < end) and not (should_stop and should_stop()):
            self.wake(wake_ms)

    def wake(self, timeout_ms: int) -> Command | None:
        """One turn of the loop: wait up to ``timeout_ms`` for a message, handle every message queued behind
        it, then :meth:`poll`. The queue is emptied before the watchdog looks, so it judges the robot, not
        this loop: after a slow turn (a pushed policy being loaded, a busy machine) the robot's state is
        waiting in the socket, and the tick acts on its newest value instead of damping on the first one."""
        self.link.turn(self.clock())
        try:
            if self.lc.handle_timeout(timeout_ms) > 0:
                for _ in range(MAX_BATCH):
                    if self.lc.handle_timeout(0) <= 0:
                        break
        except OSError:  # a signal interrupted the wait (EINTR): the caller checks its stop flag, goes on
            return None
        return self.poll()

    def close(self) -> None:
        for s in self._subs:
            self.lc.unsubscribe(s)
