"""Whether a pushed policy fits the robot the agent drives: its layout (robot, joints, observation, control
rate, history) and the safety limits it was trained under (:mod:`tiangou.deploy.layout`)."""

from __future__ import annotations

from tiangou.deploy.layout import PolicyLayout
from tiangou.errors import DeployError, SafetyLimitsMismatch
from tiangou.robots.safety import SafetyLimits
from tiangou.robots.spec import RobotSpec
from tiangou.sim.observations import policy_layout, policy_size

#: the longest observation window a policy may ask the agent to keep (the Transformer's H)
MAX_HISTORY = 256


def check_limits(layout: PolicyLayout, mine: SafetyLimits) -> None:
    """Refuse a policy trained under other command limits than ``mine`` (:class:`SafetyLimitsMismatch`, naming
    both values). A bundle from before the limits were recorded (no ``safety``) is judged by its
    ``torque_limit`` (its training PD clamp, then also the torque window) alone: it did not record a rate limit."""
    if layout.safety is not None:
        diffs = layout.safety.differences(mine)
        note = ""
    else:
        diffs = mine.overridden(torque_limit=layout.torque_limit).differences(mine)
        note = " (its PD torque clamp: the bundle predates recorded safety limits)"
    if diffs:
        raise SafetyLimitsMismatch("; ".join(
            f"bundle trained under {name} {theirs:g} {unit}{note}, this agent enforces {enforced:g} {unit}"
            for name, unit, theirs, enforced in diffs))


def misfit(layout: dict | PolicyLayout, spec: RobotSpec, dt: float, control_hz: float,
           limits: SafetyLimits) -> str | None:
    """Why a policy's layout does not fit ``spec`` driven every ``dt`` s under ``limits`` (None when it does)."""
    try:
        lay = PolicyLayout.parse(layout, "layout")
        if lay.robot != spec.name:
            return f"robot {lay.robot!r}, this agent drives {spec.name!r}"
        if lay.joints != list(spec.joint_names):
            return f"joints {lay.joints} differ from this robot's {spec.joint_names}"
        if lay.num_actions != 12:
            return f"{lay.num_actions} actions, this robot has 12 joints"
        expected = [tuple(b) for b in policy_layout(lay.ref_horizon)]
        if lay.obs_layout != expected or lay.obs_dim != policy_size(len(lay.ref_horizon)):
            return (f"observation layout {[list(b) for b in lay.obs_layout]} (dim {lay.obs_dim}), this agent "
                    f"builds {[list(b) for b in expected]}")
        if abs(lay.control_dt - dt) > 1e-9:
            return f"control_dt {lay.control_dt} s, this agent runs at {control_hz:g} Hz"
        if not 1 <= lay.history <= MAX_HISTORY:
            return f"observation history {lay.history}, expected 1 to {MAX_HISTORY} observations"
        check_limits(lay, limits)
    except DeployError as exc:  # a malformed layout (naming the field) or other safety limits
        return str(exc)
    return None
