"""The robot's command limits: the one source of the safety window every PD target passes.

A robot's YAML (``conf/robots/<robot>.yaml``) declares them in its ``safety`` block:
``torque_limit`` (``kp |q_des − q|`` within this [N·m]; null: the robot's peak joint torque, so the
figure is written once, in ``torque_limits``) and ``max_target_rate`` (``|q_des − previous q_des|``
within this times the control period [rad/s]).

Everything that enforces or simulates them reads :attr:`tiangou.robots.spec.RobotSpec.safety`: the
training env's safety clamp (``env.safety_clamp``), the robot-side agent's safety layer
(:mod:`tiangou.deploy.safety`), the deploy bundle (which records the limits its policy was trained
under, so the agent can refuse a policy trained under another window) and the CLI. The env and the
agent may narrow or widen them for an experiment (``env.safety_clamp.torque_limit``,
``deploy.agent.torque_limit``, …, null by default: the robot's); the agent then refuses bundles
trained under other numbers than its own.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from pydantic import Field

from tiangou.config import Section

if TYPE_CHECKING:
    from tiangou.robots.spec import RobotSpec


class RobotSafety(Section):
    """The ``safety`` block of a robot YAML (the torque window may be left to the robot's peak torque)."""

    torque_limit: float | None = Field(None, gt=0, description=(
        "kp |q_des − q| within this [N·m]; null: the robot's peak joint torque (the largest of "
        "torque_limits × transmission)."))
    max_target_rate: float = Field(gt=0, description="Rate limit on joint target changes [rad/s].")


class SafetyLimits(Section):
    """A robot's command limits, resolved: the torque window and the target rate limit.

    ``torque_limit``: ``kp |q_des − q|`` within this [N·m] (the target error kept within
    ``torque_limit / kp`` of the measured joint); ``max_target_rate``: ``|q_des − prev|`` within
    ``max_target_rate · dt`` [rad/s].
    """

    torque_limit: float = Field(gt=0, description="kp |q_des − q| within this [N·m].")
    max_target_rate: float = Field(gt=0, description="Rate limit on joint target changes [rad/s].")

    def overridden(self, torque_limit: float | None = None, max_target_rate: float | None = None) -> SafetyLimits:
        """These limits with the given ones in place (None: keep this one)."""
        return SafetyLimits(
            torque_limit=self.torque_limit if torque_limit is None else torque_limit,
            max_target_rate=self.max_target_rate if max_target_rate is None else max_target_rate)

    def differences(self, other: SafetyLimits) -> list[tuple[str, str, float, float]]:
        """The limits that differ from ``other``: (name, unit, this one, the other's) each."""
        pairs = (("torque limit", "N·m", self.torque_limit, other.torque_limit),
                 ("target rate limit", "rad/s", self.max_target_rate, other.max_target_rate))
        return [(name, unit, mine, theirs) for name, unit, mine, theirs in pairs
                if abs(mine - theirs) > 1e-9 * max(1.0, abs(theirs))]


def resolve_limits(spec: RobotSpec, torque_limit: float | None = None,
                   max_target_rate: float | None = None) -> SafetyLimits:
    """Robot ``spec``'s limits with the given ones in place (None: the robot's); both given: the robot
    need not declare any."""
    if torque_limit is not None and max_target_rate is not None:
        return SafetyLimits(torque_limit=torque_limit, max_target_rate=max_target_rate)
    return spec.safety.overridden(torque_limit, max_target_rate)
