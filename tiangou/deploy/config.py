"""The ``deploy`` section (``conf/deploy.yaml``): the LCM link, the policy push and the robot-side agent.

Units: seconds, radians, N·m. The agent's safety limits are checked on every command it sends
(:mod:`tiangou.deploy.safety`); they are the robot's (``safety`` in ``conf/robots/<robot>.yaml``,
:class:`tiangou.robots.safety.SafetyLimits`) unless ``torque_limit``/``max_target_rate`` are set here,
and the agent refuses a bundle trained under other limits. The PD gains it sends are the training
env's (``env.kp``/``env.kd``) unless ``kp``/``kd`` are set here.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

from pydantic import Field, model_validator

from tiangou.config import Section
from tiangou.robots.safety import SafetyLimits, resolve_limits

if TYPE_CHECKING:
    from tiangou.robots.spec import RobotSpec

#: LCM's UDP multicast on the default group and port, kept on this host (ttl=0)
DEFAULT_LCM_URL = "udpm://239.255.76.67:7667?ttl=0"


class JoystickConfig(Section):
    """How ``rc_command`` sticks become the velocity command (walk-these-ways' mapping)."""

    max_forward: float = Field(0.9, gt=0, description="left_stick[1] = +1 → forward speed [m/s] (paper: 0.9).")
    max_backward: float = Field(0.8, gt=0, description="left_stick[1] = -1 → backward speed [m/s] (paper: 0.8).")
    max_yaw_rate: float = Field(1.0, gt=0, description="right_stick[0] = -1 → yaw rate to the left [rad/s] (paper: 1.0).")
    deadband: float = Field(0.05, ge=0, lt=1, description="Stick values below this count as zero.")
    stop_switch: str = Field("left_upper_switch", description="rc_command field whose value 1 stops the policy (damping).")
    timeout_s: float = Field(0.5, gt=0, description="No rc_command for this long: the command returns to zero (stand).")


class AgentConfig(Section):
    """The robot-side agent: control loop, reference playback and the safety layer."""

    robot: str = Field("tiangou", description="The robot the agent runs on (conf/robots/<name>.yaml).")
    control_hz: float = Field(50.0, gt=0, description="Control loop rate [Hz]; must match the policy's control_dt.")
    watchdog_s: float = Field(0.09, gt=0, description="Damping when no state has arrived for this long [s]; checked "
                                                       "every wake_s, so damping leaves within 100 ms.")
    wake_s: float = Field(0.002, gt=0, description="Main loop wake period [s] (LCM handling, watchdog).")
    damping_kd: float = Field(2.0, ge=0, description="Damping command: kp 0 and this kd [N·m·s/rad].")
    ramp_s: float = Field(2.0, ge=0, description="Start-up ramp from the measured pose to the default pose [s].")
    max_target_rate: float | None = Field(None, gt=0, description="Rate limit on joint target changes [rad/s] (null: "
                                                                  "the robot's, safety in conf/robots/<robot>.yaml).")
    torque_limit: float | None = Field(None, gt=0, description="kp |q_des - q| kept within this [N·m] (null: the robot's).")
    kp: float | None = Field(None, gt=0, description="PD Kp sent to the bridge (null: the policy's training Kp).")
    kd: float | None = Field(None, ge=0, description="PD Kd sent to the bridge (null: the policy's training Kd).")
    payload_kg: float = Field(0.0, ge=0, description="Load carried [kg]: added to the gravity offset's mass.")
    command_source: Literal["clip", "joystick"] = Field(
        "clip", description="The observation's velocity command. clip: the reference velocity of the clip the "
                            "joystick selected (what the policy saw in training); joystick: the stick's velocity "
                            "itself (for a policy trained on a continuum of commands).")
    yaw_weight: float = Field(0.5, gt=0, description="Clip selection distance: metres per second per rad/s of yaw rate.")
    root_leash_m: float = Field(0.3, ge=0, description="How far the reference root may run from the robot [m] (the "
                                "training env ends an episode at 0.6 m); 0: re-anchor at the robot every tick. "
                                "A bridge whose state_estimator p is all zeros gets 0 automatically.")
    yaw_leash_rad: float = Field(0.5, ge=0, description="How far the reference heading may turn from the robot's [rad].")
    reverse_via_stand_s: float = Field(
        0.5, ge=0, description="A switch that reverses the base velocity (forward to backward and back) plays the "
                               "Stand clip this long first [s] (tiangou.deploy.reference; beyond the paper); 0: every "
                               "switch is direct.")
    state_dir: str | None = Field(None, description="Where the agent keeps the last good policy (null: <state>/agent).")
    key_env: str = Field("TIANGOU_DEPLOY_KEY", description="Environment variable holding the shared HMAC key (hex).")
    key_file: str | None = Field(None, description="A file holding the key (hex), used when the variable is unset.")
    joystick: JoystickConfig = Field(default_factory=JoystickConfig)

    def limits(self, spec: RobotSpec) -> SafetyLimits:
        """The limits this agent enforces on robot ``spec``: the robot's, with this section's in place."""
        return resolve_limits(spec, self.torque_limit, self.max_target_rate)


class WireConfig(Section):
    """Joint order and signs on the wire, relative to the platform's FR, FL, RR, RL × (abduction, thigh, calf).

    wire[i] = sign[i] · platform[order[i]]. The identity fits walk-these-ways' lcm_position bridge on a
    Go1 (Unitree's motor order is the platform's) and the simulated Tiangou.
    """

    order: list[int] = Field(default_factory=lambda: list(range(12)), description="Platform joint index of each wire slot.")
    sign: list[float] = Field(default_factory=lambda: [1.0] * 12, description="+1 or -1 per wire slot.")

    @model_validator(mode="after")
    def _permutation(self) -> WireConfig:
        if sorted(self.order) != list(range(12)):
            raise ValueError(f"order: expected a permutation of 0..11, got {self.order}")
        if len(self.sign) != 12 or any(s not in (-1.0, 1.0) for s in self.sign):
            raise ValueError(f"sign: expected 12 values of +1 or -1, got {self.sign}")
        return self


class DeployConfig(Section):
    """Policy push over LCM and the robot-side programs."""

    lcm_url: str = Field(DEFAULT_LCM_URL, description="LCM provider URL (udpm://… with ttl=0 stays on this host; memq:// in one process).")
    alias: str = Field("champion", description="Registry alias deployed by default: the best policy measured by `tiangou evaluate`.")
    registry_name: str = Field("tiangou-policy", description="Registered model name.")
    deployed_alias: str = Field("deployed", description="Alias moved to the version an agent accepted.")
    chunk_size: int = Field(32768, ge=1024, le=60000, description="Bytes per chunk (below LCM's 64 kB fragment size).")
    chunks_per_ms: float = Field(2.0, gt=0, description="Send pacing: at most this many chunks per millisecond.")
    ack_timeout_s: float = Field(5.0, gt=0, description="Wait this long for an acknowledgement per commit [s].")
    retries: int = Field(3, ge=0, description="Commits that resend missing chunks before the final one.")
    include_onnx: bool = Field(True, description="Ship the ONNX file beside TorchScript (the agent can run either).")
    runtime: Literal["torchscript", "onnx"] = Field("torchscript", description="What the agent runs.")
    agent: AgentConfig = Field(default_factory=AgentConfig)
    wire: WireConfig = Field(default_factory=WireConfig)
