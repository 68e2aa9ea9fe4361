"""The schema of a robot description file (``conf/robots/<name>.yaml``): the pydantic models and the leg order.

Kept apart from :mod:`tiangou.robots.spec` (the loaded robot) so that the URDF writer
(:mod:`tiangou.robots.urdf_builder`) reads the description without importing the loader that calls it.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field, field_validator, model_validator

from tiangou.config import Section
from tiangou.robots.geometry import QuadrupedGeometry
from tiangou.robots.safety import RobotSafety

LEG_ORDER: tuple[str, ...] = ("FR", "FL", "RR", "RL")
JOINT_KINDS: tuple[str, ...] = ("abduction", "thigh", "calf")

Vec3 = tuple[float, float, float]
Triplet = tuple[float, float, float]


class LegSpec(Section):
    """One leg: its three joints (abduction, thigh, calf), its foot link and its hip link."""

    joints: tuple[str, str, str] = Field(description="Joint names: abduction/extension, thigh, calf.")
    foot: str = Field(description="Foot (toe) link name; its frame origin is the contact point's centre.")
    hip_link: str = Field(description="Hip link (child of the abduction joint).")


class LimitsSpec(Section):
    """Joint position limits [rad] per joint kind (abduction, thigh, calf), the same on every leg."""

    lower: Triplet
    upper: Triplet

    @model_validator(mode="after")
    def _ordered(self) -> LimitsSpec:
        for kind, lo, hi in zip(JOINT_KINDS, self.lower, self.upper, strict=True):
            if lo >= hi:
                raise ValueError(f"{kind}: lower limit {lo} must be below upper limit {hi}")
        return self


class PDSpec(Section):
    """Joint PD gains: kp [N·m/rad], kd [N·m·s/rad]."""

    kp: float = Field(gt=0)
    kd: float = Field(ge=0)


class BodyMarkers(Section):
    """Body markers in the base frame [m]: centre, head and tail (paper §III-B)."""

    centre: Vec3 = (0.0, 0.0, 0.0)
    head: Vec3
    tail: Vec3


class RobotSpecFile(Section):
    """Schema of ``conf/robots/<name>.yaml``."""

    name: str
    description: str = ""
    urdf: str | None = Field(None, description="URDF path relative to the YAML file, or package:path for a file shipped in an installed Python package (or use build:).")
    build: QuadrupedGeometry | None = Field(None, description="Parametric model written into a URDF.")
    base_link: str
    legs: dict[str, LegSpec]
    default_pose: Triplet | tuple[float, ...] = Field(description="Per-leg triplet or all 12 angles [rad].")
    joint_limits: LimitsSpec
    torque_limits: Triplet = Field(description="Peak torque of the actuator (servo) per joint kind [N·m].")
    transmission: Triplet = Field((1.0, 1.0, 1.0), description=(
        "Gear ratio between servo and joint per joint kind (abduction, thigh, calf): the joint's peak torque is "
        "torque_limits x transmission. 1.0 (direct drive) is the paper as printed: it gives one figure, 57.5 N·m, "
        "and does not say whether a joint is geared. See docs/feasibility.md."))
    pd: PDSpec
    safety: RobotSafety | None = Field(None, description=(
        "The command limits every PD target is kept within (tiangou.robots.safety): the env's safety clamp, "
        "the robot agent and the deploy bundle read them from here; null: none declared (the agent refuses "
        "to run this robot)."))
    markers: BodyMarkers
    foot_radius: float = Field(gt=0, description="Foot sphere radius [m].")
    base_rotation: tuple[float, ...] | None = Field(
        None, description="Orientation of the URDF base link when the robot stands x-forward, z-up "
                          "(motion_imitation's INIT_ROT): roll, pitch, yaw [rad] (URDF rpy, "
                          "R = Rz(yaw) Ry(pitch) Rx(roll)) or a quaternion x, y, z, w (normalised); "
                          "default none (identity).")
    joint_offsets: Triplet = Field((0.0, 0.0, 0.0), description=(
        "Zero offset per joint kind [rad] added to a recorded motion's angles (after joint_directions) to get the "
        "URDF's: q_urdf = direction · q_log + offset. Applied where another robot's motion is read "
        "(motion_imitation JSON); a source whose stance feet float or sink may need it."))
    joint_directions: Triplet = Field((1.0, 1.0, 1.0), description=(
        "Sign per joint kind (+1 or -1) of a recorded motion's angles relative to the URDF's joint axes."))
    reference_figures: dict[str, float] = Field(default_factory=dict, description="Figures quoted in the paper.")

    @field_validator("transmission")
    @classmethod
    def _positive_ratio(cls, ratio: Triplet) -> Triplet:
        if any(not np.isfinite(r) or r <= 0 for r in ratio):
            raise ValueError(f"expected 3 positive gear ratios (abduction, thigh, calf), got {list(ratio)}")
        return ratio

    @field_validator("joint_directions")
    @classmethod
    def _signs(cls, signs: Triplet) -> Triplet:
        if any(v not in (1.0, -1.0) for v in signs):
            raise ValueError(f"expected +1 or -1 per joint kind (abduction, thigh, calf), got {list(signs)}")
        return signs

    @field_validator("legs")
    @classmethod
    def _four_legs(cls, legs: dict[str, LegSpec]) -> dict[str, LegSpec]:
        if set(legs) != set(LEG_ORDER):
            raise ValueError(f"expected legs {list(LEG_ORDER)}, got {sorted(legs)}")
        return legs

    @field_validator("default_pose")
    @classmethod
    def _pose_len(cls, pose: tuple[float, ...]) -> tuple[float, ...]:
        if len(pose) not in (3, 12):
            raise ValueError(f"expected 3 (per leg) or 12 angles, got {len(pose)}")
        return pose

    @field_validator("base_rotation")
    @classmethod
    def _rotation(cls, rot: tuple[float, ...] | None) -> tuple[float, ...] | None:
        if rot is None:
            return None
        if len(rot) not in (3, 4):
            raise ValueError(f"expected 3 numbers (roll, pitch, yaw [rad]) or 4 (quaternion x, y, z, w), got {len(rot)}")
        arr = np.asarray(rot, dtype=float)
        if not np.all(np.isfinite(arr)):
            raise ValueError("values must be finite numbers")
        if len(rot) == 4:
            norm = float(np.linalg.norm(arr))
            if norm < 1e-9:
                raise ValueError("quaternion (x, y, z, w) must not be zero")
            return tuple(float(v) for v in arr / norm)
        return tuple(float(v) for v in arr)

    @model_validator(mode="after")
    def _one_source(self) -> RobotSpecFile:
        if (self.urdf is None) == (self.build is None):
            raise ValueError("give exactly one of 'urdf' (a file) or 'build' (a parametric model)")
        return self
