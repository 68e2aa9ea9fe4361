"""Parametric geometry of a quadruped (and its wheels), the input of the URDF builder.

All lengths in metres, masses in kilograms. The base frame is the trunk's centre: x forward,
y left, z up. ``hip_offset`` is the front-right hip (+x, -y); the other legs mirror it.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from tiangou.config import Section

Vec3 = tuple[float, float, float]


class TrunkGeometry(Section):
    """The trunk box; ``mass`` may be left out when ``total_mass`` fixes it."""

    size: Vec3 = Field(description="Box size x, y, z [m].")
    mass: float | None = Field(None, gt=0, description="Trunk mass [kg]; default: total_mass minus the rest.")


class LinkGeometry(Section):
    """A leg segment as a capsule-like cylinder along its length."""

    length: float = Field(ge=0, description="Joint-to-joint length [m] (0 for the hip).")
    radius: float = Field(gt=0, description="Cylinder radius [m].")
    mass: float = Field(gt=0, description="Mass [kg].")


class FootGeometry(Section):
    radius: float = Field(gt=0, description="Foot sphere radius [m].")
    mass: float = Field(gt=0, description="Foot mass [kg].")


class RotorGeometry(Section):
    """Motor rotors, one per joint, fixed to the link that carries that joint's motor."""

    mass: float = Field(gt=0)
    radius: float = Field(0.035, gt=0)
    length: float = Field(0.02, gt=0)


class SuspensionGeometry(Section):
    """A single trailing arm carrying a wheel, on a sprung revolute joint about y."""

    length: float = Field(gt=0, description="Pivot-to-axle length [m] along +x (front) or -x (rear).")
    mass: float = Field(gt=0)
    stiffness: float = Field(gt=0, description="Spring stiffness [N·m/rad] (applied by the simulator).")
    damping: float = Field(ge=0, description="Spring damping [N·m·s/rad].")
    travel: float = Field(0.3, gt=0, description="Joint range ± [rad].")


class WheelGeometry(Section):
    """A wheel pair (left and right, mirrored in y): hub motors or casters on trailing arms."""

    kind: Literal["hub", "caster"]
    position: Vec3 = Field(description="Right wheel's axle (hub) or arm pivot (caster) in the base frame [m].")
    radius: float = Field(gt=0)
    width: float = Field(gt=0)
    mass: float = Field(gt=0, description="Mass of one wheel [kg].")
    suspension: SuspensionGeometry | None = None

    @model_validator(mode="after")
    def _caster_has_arm(self) -> WheelGeometry:
        if self.kind == "caster" and self.suspension is None:
            raise ValueError("a caster wheel needs a 'suspension' (single trailing arm)")
        return self


class QuadrupedGeometry(Section):
    """Everything the URDF builder needs."""

    total_mass: float | None = Field(None, gt=0, description="If set, the trunk takes the remainder [kg].")
    trunk: TrunkGeometry
    hip_offset: Vec3 = Field(description="Front-right abduction joint in the base frame [m].")
    thigh_offset_y: float = Field(description="Thigh joint offset from the abduction joint, outward in y [m].")
    hip: LinkGeometry
    thigh: LinkGeometry
    calf: LinkGeometry
    foot: FootGeometry
    rotor: RotorGeometry | None = None
    wheels: list[WheelGeometry] = Field(default_factory=list)
    joint_damping: float = Field(0.0, ge=0)
    joint_friction: float = Field(0.0, ge=0)

    @model_validator(mode="after")
    def _mass_given(self) -> QuadrupedGeometry:
        if self.trunk.mass is None and self.total_mass is None:
            raise ValueError("give trunk.mass or total_mass")
        return self

    def non_trunk_mass(self) -> float:
        """Mass of everything but the trunk [kg]."""
        leg = self.hip.mass + self.thigh.mass + self.calf.mass + self.foot.mass
        if self.rotor is not None:
            leg += 3 * self.rotor.mass
        wheels = 0.0
        for w in self.wheels:
            wheels += 2 * w.mass + (2 * w.suspension.mass if w.suspension else 0.0)
        return 4 * leg + wheels

    def trunk_mass(self) -> float:
        """The trunk's mass [kg]: given, or what is left of ``total_mass``."""
        if self.trunk.mass is not None:
            return self.trunk.mass
        assert self.total_mass is not None
        mass = self.total_mass - self.non_trunk_mass()
        if mass <= 0:
            raise ValueError(f"total_mass {self.total_mass} kg leaves no mass for the trunk")
        return mass


def legged_length_extension(g: QuadrupedGeometry) -> float:
    """How far the wheels extend the body's length in legged mode [m] (overall x extent − trunk length)."""
    lo, hi = -g.trunk.size[0] / 2, g.trunk.size[0] / 2
    for w in g.wheels:
        x = w.position[0]
        if w.suspension is not None:
            x += (1.0 if x >= 0 else -1.0) * w.suspension.length
        lo, hi = min(lo, x - w.radius), max(hi, x + w.radius)
    return (hi - lo) - g.trunk.size[0]
