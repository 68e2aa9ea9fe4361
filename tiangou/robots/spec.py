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
from pydantic import ValidationError

from tiangou.config import deep_merge, describe_validation_error, read_yaml
from tiangou.errors import RobotSpecError
from tiangou.paths import atomic_write, conf_dir, state_dir
from tiangou.robots.description import (  # noqa: F401 - the schema's names, importable from here as before
    JOINT_KINDS,
    LEG_ORDER,
    BodyMarkers,
    LegSpec,
    LimitsSpec,
    PDSpec,
    RobotSpecFile,
    Triplet,
    Vec3,
)
from tiangou.robots.safety import SafetyLimits
from tiangou.robots.urdf_builder import build_urdf
from tiangou.robots.urdf_model import parse_urdf
from tiangou.transforms import matrix_to_quat, quat_to_matrix, rpy_to_matrix


class RobotSpec:
    """A loaded robot description with its numbers as arrays (see module docstring for the order)."""

    def __init__(self, model: RobotSpecFile, source: Path, urdf_path: Path):
        self.model = model
        self.source = source
        self.name = model.name
        #: the URDF on disk (a parametric robot's is written by :func:`load_robot`)
        self.urdf_path = urdf_path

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
        return RobotSpec(model, self.source, self.urdf_path)  # the URDF holds servo limits only: unchanged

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


def write_urdf(model: RobotSpecFile) -> Path:
    """The URDF of a parametric robot (``build:``), written under the state folder when it differs."""
    assert model.build is not None
    text = build_urdf(model.name, model.build, model)
    out = state_dir() / "robots" / f"{model.name}.urdf"
    out.parent.mkdir(parents=True, exist_ok=True)
    if not out.exists() or out.read_text() != text:
        with atomic_write(out) as tmp:
            tmp.write_text(text)
    return out


def check_names(spec: RobotSpec) -> None:
    """Every joint and link the robot YAML names must exist in its URDF, with the right kind."""
    urdf = parse_urdf(spec.urdf_path)
    src = spec.source
    if spec.model.base_link not in urdf.links:
        raise RobotSpecError(f"{src}: base_link: link {spec.model.base_link!r} not in {urdf.path.name}")
    for leg, legspec in spec.model.legs.items():
        for kind, jname in zip(JOINT_KINDS, legspec.joints, strict=True):
            j = urdf.joints.get(jname)
            if j is None:
                raise RobotSpecError(f"{src}: legs.{leg}.joints: {kind} joint {jname!r} not in {urdf.path.name}")
            if j.kind not in ("revolute", "continuous"):
                raise RobotSpecError(f"{src}: legs.{leg}.joints: joint {jname!r} is {j.kind}, expected revolute")
        for fieldname in ("foot", "hip_link"):
            link = getattr(legspec, fieldname)
            if link not in urdf.links:
                raise RobotSpecError(f"{src}: legs.{leg}.{fieldname}: link {link!r} not in {urdf.path.name}")


def robot_data(path: Path, _seen: tuple[Path, ...] = ()) -> dict[str, object]:
    """The YAML data of a robot description, with an ``extends:`` base merged in.

    A variant (``extends: tiangou``, a robot name or a YAML path relative to this file) is its base with the
    variant's fields in place: mappings merge key by key, anything else (a list, a number) replaces the base's.
    A base's relative ``urdf:`` path stays relative to the base's file. Used for a reading of the same robot
    (``conf/robots/tiangou_calf15.yaml``: Tiangou with a geared knee), which keeps the base's ``name``.
    """
    data = read_yaml(path)
    base = data.pop("extends", None)
    if base is None:
        return data
    if not isinstance(base, str) or not base:
        raise RobotSpecError(f"{path}: extends: expected a robot name or a YAML path, got {base!r}")
    base_path = (path.parent / base).resolve() if Path(base).suffix in (".yaml", ".yml") else robot_yaml(base)
    if not base_path.exists():
        raise RobotSpecError(f"{path}: extends: file {base_path} does not exist")
    if base_path in (*_seen, path):
        chain = " -> ".join(str(p.name) for p in (*_seen, path, base_path))
        raise RobotSpecError(f"{path}: extends: a cycle ({chain})")
    inherited = robot_data(base_path, (*_seen, path))
    urdf = inherited.get("urdf")
    if isinstance(urdf, str) and "urdf" not in data and not _PACKAGE_PATH.match(urdf):
        inherited["urdf"] = str((base_path.parent / urdf).resolve())
    return deep_merge(inherited, data)


def load_robot(name_or_path: str | Path) -> RobotSpec:
    """Load and validate a robot description; errors name the file and the field.

    A URDF file the YAML names is checked against the YAML's joint and link names; a parametric robot's
    URDF is written here (:func:`write_urdf`), so the loaded spec's ``urdf_path`` is a plain file.
    """
    path = robot_yaml(name_or_path)
    data = robot_data(path)
    try:
        model = RobotSpecFile.model_validate(data)
    except ValidationError as exc:
        raise RobotSpecError(describe_validation_error(exc, "", str(path))) from None
    if model.urdf is None:
        return RobotSpec(model, path, write_urdf(model))
    spec = RobotSpec(model, path, resolve_urdf(model.urdf, path))
    check_names(spec)
    return spec
