"""RobotSpec: everything the platform needs to know about a quadruped, from a YAML file.

A robot is a URDF plus ``conf/robots/<name>.yaml``. The YAML either points at a URDF file
(``urdf: path``, relative to the YAML, or ``urdf: package:path`` for a file shipped in an installed
Python package, e.g. ``pybullet_data:a1/a1.urdf``) or carries a parametric ``build:`` block from which
:mod:`tiangou.robots.urdf_builder` writes one. Either way it names, per leg in the platform's
canonical order FR, FL, RR, RL (Unitree's), the three joints (abduction/"extension", thigh, calf),
the foot link and the hip link, plus the default pose, joint and torque limits, PD gains and the
body markers (centre, head, tail) used by retargeting.

Joint vectors everywhere in the platform are shape (12,) in that order: leg-major, then
(abduction, thigh, calf).
"""

from __future__ import annotations

import re
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np
from pydantic import Field, ValidationError, field_validator, model_validator

from tiangou.config import Section, describe_validation_error, read_yaml
from tiangou.errors import RobotSpecError
from tiangou.paths import atomic_write, conf_dir, state_dir
from tiangou.robots.geometry import QuadrupedGeometry
from tiangou.robots.safety import RobotSafety, SafetyLimits
from tiangou.transforms import matrix_to_quat, quat_to_matrix, rpy_to_matrix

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


class RobotSpec:
    """A loaded robot description with its numbers as arrays (see module docstring for the order)."""

    def __init__(self, model: RobotSpecFile, source: Path):
        self.model = model
        self.source = source
        self.name = model.name

    # -- names -----------------------------------------------------------------------------------
    @property
    def leg_names(self) -> tuple[str, ...]:
        return LEG_ORDER

    @cached_property
    def joint_names(self) -> list[str]:
        """The 12 actuated joint names in platform order."""
        return [j for leg in LEG_ORDER for j in self.model.legs[leg].joints]

    @cached_property
    def foot_links(self) -> list[str]:
        return [self.model.legs[leg].foot for leg in LEG_ORDER]

    @cached_property
    def hip_links(self) -> list[str]:
        return [self.model.legs[leg].hip_link for leg in LEG_ORDER]

    # -- numbers ---------------------------------------------------------------------------------
    @cached_property
    def default_q(self) -> np.ndarray:
        """Default (standing) joint angles [rad], shape (12,)."""
        pose = np.asarray(self.model.default_pose, dtype=float)
        return np.tile(pose, 4) if pose.size == 3 else pose

    @cached_property
    def q_lower(self) -> np.ndarray:
        """Lower joint limits [rad], shape (12,)."""
        return np.tile(np.asarray(self.model.joint_limits.lower, dtype=float), 4)

    @cached_property
    def q_upper(self) -> np.ndarray:
        """Upper joint limits [rad], shape (12,)."""
        return np.tile(np.asarray(self.model.joint_limits.upper, dtype=float), 4)

    @cached_property
    def servo_torque_limits(self) -> np.ndarray:
        """Peak actuator (servo) torques [N·m], shape (12,), before any transmission."""
        return np.tile(np.asarray(self.model.torque_limits, dtype=float), 4)

    @cached_property
    def transmission(self) -> np.ndarray:
        """Servo-to-joint gear ratio per joint, shape (12,) (1.0: direct drive)."""
        return np.tile(np.asarray(self.model.transmission, dtype=float), 4)

    @cached_property
    def torque_limits(self) -> np.ndarray:
        """Peak joint torques [N·m], shape (12,): servo peak × transmission."""
        return self.servo_torque_limits * self.transmission

    @property
    def actuator_reading(self) -> str:
        """The actuator reading every torque figure is measured under, e.g. ``direct drive (ratio 1.0)`` or
        ``transmission 1.0/1.0/2.0 (abduction/thigh/calf)``."""
        ratio = self.model.transmission
        if all(r == 1.0 for r in ratio):
            return "direct drive (ratio 1.0)"
        return f"transmission {'/'.join(f'{r:g}' for r in ratio)} (abduction/thigh/calf)"

    def with_transmission(self, ratio: Triplet | list[float]) -> RobotSpec:
        """The same robot under another actuator reading (gear ratio per joint kind)."""
        try:
            model = RobotSpecFile.model_validate({**self.model.model_dump(), "transmission": tuple(ratio)})
        except ValidationError as exc:
            raise RobotSpecError(describe_validation_error(exc, "", str(self.source))) from None
        return RobotSpec(model, self.source)

    def joints_from_log(self, q: np.ndarray) -> np.ndarray:
        """A recorded motion's joint angles (..., 12) in the URDF's convention (``joint_directions``,
        ``joint_offsets``); unchanged (a float copy) when both are the identity."""
        q = np.array(q, dtype=float)
        m = self.model
        if m.joint_offsets == (0.0, 0.0, 0.0) and m.joint_directions == (1.0, 1.0, 1.0):
            return q
        return q * np.tile(np.asarray(m.joint_directions), 4) + np.tile(np.asarray(m.joint_offsets), 4)

    @cached_property
    def safety(self) -> SafetyLimits:
        """The robot's command limits (the YAML's ``safety`` block; a null torque limit: the peak joint torque)."""
        block = self.model.safety
        if block is None:
            raise RobotSpecError(f"{self.source}: safety: the robot declares no command limits (add a 'safety' "
                                 f"block with max_target_rate [rad/s] and optionally torque_limit [N·m])")
        torque = block.torque_limit if block.torque_limit is not None else float(np.max(self.torque_limits))
        return SafetyLimits(torque_limit=torque, max_target_rate=block.max_target_rate)

    @property
    def kp(self) -> float:
        return self.model.pd.kp

    @property
    def kd(self) -> float:
        return self.model.pd.kd

    @property
    def foot_radius(self) -> float:
        return self.model.foot_radius

    @cached_property
    def body_markers(self) -> np.ndarray:
        """Centre, head and tail in the base frame [m], shape (3, 3)."""
        m = self.model.markers
        return np.array([m.centre, m.head, m.tail], dtype=float)

    @property
    def has_base_rotation(self) -> bool:
        """Whether the YAML declares a ``base_rotation`` (else the URDF base is x-forward, z-up)."""
        return self.model.base_rotation is not None

    @cached_property
    def base_rotation(self) -> np.ndarray:
        """R_c (3, 3): the URDF base link's orientation when the robot stands x-forward, z-up.

        Identity unless the YAML declares ``base_rotation``. A body-frame vector v is R_c · v_urdf
        for v_urdf in the URDF base frame; the body's world orientation is R(base_quat) · R_cᵀ.
        """
        rot = self.model.base_rotation
        if rot is None:
            return np.eye(3)
        if len(rot) == 3:
            return rpy_to_matrix(np.asarray(rot, dtype=float))
        return quat_to_matrix(np.asarray(rot, dtype=float))

    @cached_property
    def base_quat_offset(self) -> np.ndarray:
        """R_c as a unit quaternion (x, y, z, w), shape (4,): (0, 0, 0, 1) by default."""
        rot = self.model.base_rotation
        if rot is None:
            return np.array([0.0, 0.0, 0.0, 1.0])
        if len(rot) == 4:
            return np.asarray(rot, dtype=float)
        return matrix_to_quat(self.base_rotation)

    # -- files -----------------------------------------------------------------------------------
    @cached_property
    def urdf_path(self) -> Path:
        """The URDF on disk; a parametric robot is written under the state folder on first use."""
        if self.model.urdf is not None:
            return resolve_urdf(self.model.urdf, self.source)
        from tiangou.robots.urdf_builder import build_urdf

        assert self.model.build is not None
        text = build_urdf(self.name, self.model.build, self)
        out = state_dir() / "robots" / f"{self.name}.urdf"
        out.parent.mkdir(parents=True, exist_ok=True)
        if not out.exists() or out.read_text() != text:
            with atomic_write(out) as tmp:
                tmp.write_text(text)
        return out

    def __repr__(self) -> str:
        return f"RobotSpec({self.name!r}, source={str(self.source)!r})"


_PACKAGE_PATH = re.compile(r"^(?P<package>[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)*):(?P<rest>[^/\\].*)$")


def resolve_urdf(text: str, source: Path) -> Path:
    """The file named by a spec's ``urdf:`` field.

    ``package:relative/path`` is a file shipped inside an importable Python package (for example
    ``pybullet_data:a1/a1.urdf``), found through the package wherever it is installed (any venv,
    a Docker image, a wheel); anything else is a path relative to the YAML file ``source``.
    """
    match = _PACKAGE_PATH.match(text)
    if match and len(match["package"]) > 1:  # one letter before ':' is a Windows drive, not a package
        package = match["package"]
        try:
            root = Path(str(resources.files(package)))
        except (ModuleNotFoundError, TypeError) as exc:
            raise RobotSpecError(f"{source}: urdf: {text!r} names package {package!r}, which is not "
                                 f"installed ({exc})") from None
        path = (root / match["rest"]).resolve()
        if not path.exists():
            raise RobotSpecError(f"{source}: urdf: {text!r}: package {package!r} (at {root}) has no file "
                                 f"{match['rest']!r}")
        return path
    path = (source.parent / text).resolve()
    if not path.exists():
        raise RobotSpecError(f"{source}: urdf: file {path} does not exist")
    return path


def robot_yaml(name_or_path: str | Path) -> Path:
    """Resolve a robot name (``conf/robots/<name>.yaml``) or an explicit YAML path."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        return path.resolve()
    candidate = conf_dir() / "robots" / f"{name_or_path}.yaml"
    if not candidate.exists():
        known = sorted(p.stem for p in (conf_dir() / "robots").glob("*.yaml"))
        raise RobotSpecError(f"unknown robot {name_or_path!r}: no {candidate} (known: {', '.join(known)})")
    return candidate


def load_robot(name_or_path: str | Path) -> RobotSpec:
    """Load and validate a robot description; errors name the file and the field."""
    path = robot_yaml(name_or_path)
    data = read_yaml(path)
    try:
        model = RobotSpecFile.model_validate(data)
    except ValidationError as exc:
        raise RobotSpecError(describe_validation_error(exc, "", str(path))) from None
    spec = RobotSpec(model, path)
    if model.urdf is not None:
        from tiangou.robots.urdf_model import check_names

        check_names(spec)
    return spec
