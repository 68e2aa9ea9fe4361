"""Agent and simulated robot in one process over ``memq://``, stepped in lockstep (faster than real time).

The same programs as on the wire (:class:`~tiangou.deploy.agent.RobotAgent`,
:class:`~tiangou.deploy.sim_robot.SimRobot`), on one LCM instance, with the agent's clock set to the
simulation's: each physics step publishes the robot's state, LCM delivers it, the agent polls (ticks
at 50 Hz), its command is delivered before the next step. Results do not depend on the machine's
load, so tests and evaluations are repeatable. A push runs over the same instance (:meth:`pump`).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import lcm
import numpy as np

from tiangou.deploy.agent import RobotAgent
from tiangou.deploy.config import DeployConfig
from tiangou.deploy.joystick import Segment, segment_at
from tiangou.deploy.sim_robot import SimRobot, SimRobotConfig
from tiangou.deploy.wire import RC_COMMAND, JointMap, drain
from tiangou.robots.spec import RobotSpec
from tiangou.transforms import yaw_of

if TYPE_CHECKING:
    from tiangou.deploy.push import PushResult


class Lockstep:
    """``sim`` and ``agent`` on one ``memq://`` LCM (module docstring)."""

    def __init__(self, cfg: DeployConfig, key: bytes, spec: RobotSpec | None = None,
                 sim_cfg: SimRobotConfig | None = None, state_dir: str | Path | None = None):
        self.lc = lcm.LCM("memq://")
        joints = JointMap.from_config(cfg.wire)
        self.sim = SimRobot(self.lc, spec, sim_cfg or SimRobotConfig(), joints)
        self.agent = RobotAgent(self.lc, cfg, key, self.sim.spec, clock=lambda: self.sim.t, state_dir=state_dir)
        self.stop_switch = cfg.agent.joystick.stop_switch
        self.cfg, self.key = cfg, key

    def push(self, data: bytes, name: str | None = None, version: int = 1) -> PushResult:
        """Push bundle ``data`` to the agent over this instance (as ``name``/``version`` of the registry); the
        :class:`~tiangou.deploy.push.PushResult`."""
        from tiangou.deploy.bundle import bundle_info
        from tiangou.deploy.push import Pusher, make_manifest

        manifest = make_manifest(data, self.key, name or self.cfg.registry_name, version, "", bundle_info(data)["layout"],
                                 self.cfg.chunk_size)
        return Pusher(self.lc, 1000.0, 1.0, 1, pump=self.pump).push(manifest, data)

    def pump(self, _timeout: float = 0.0) -> None:
        """Deliver what is queued and let the agent poll (a :class:`~tiangou.deploy.push.Pusher`'s pump)."""
        drain(self.lc)
        self.agent.poll()

    def run(self, seconds: float, script: list[Segment] | None = None, rc_every: int = 25,
            state: bool = True) -> None:
        """``seconds`` of simulation; ``script`` plays from now (a joystick message every ``rc_every`` steps);
        ``state=False`` keeps the robot from publishing (a dead link, for the watchdog)."""
        steps = int(round(seconds / self.sim.cfg.sim_dt))
        t0 = self.sim.t
        self.sim.publishing = state
        for n in range(steps):
            if script is not None and n % rc_every == 0:
                seg = segment_at(script, self.sim.t - t0) or Segment(1.0, "stand")
                self.lc.publish(RC_COMMAND, seg.message(self.stop_switch).encode())
            self.sim.step(1)
            self.pump()
        self.sim.publishing = True

    def walk(self, seg: Segment, step_s: float = 0.1) -> tuple[np.ndarray, float, float]:
        """Play joystick segment ``seg`` whole, in ``step_s`` pieces so that a turn past ±π counts whole: the
        base's horizontal displacement [m] in the world frame, its heading at the start and the yaw turned
        [rad], unwrapped."""
        w = self.sim.worlds
        w.read_state()
        p0, y0 = w.pos[0, :2].copy(), float(yaw_of(w.quat[0]))
        turned, last, left = 0.0, y0, seg.seconds
        while left > 1e-9:
            step = min(step_s, left)
            self.run(step, [replace(seg, seconds=step)])
            left -= step
            w.read_state()
            now = float(yaw_of(w.quat[0]))
            turned += (now - last + np.pi) % (2 * np.pi) - np.pi
            last = now
        return w.pos[0, :2] - p0, y0, turned

    def close(self) -> None:
        self.agent.close()
        self.sim.close()
