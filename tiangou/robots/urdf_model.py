"""A minimal URDF reader: links with masses, joints with origins and axes, leg chains.

Enough to check a robot YAML against its URDF (every named joint and link exists), sum the mass,
and give :mod:`tiangou.robots.kinematics` the chain of transforms from the base to each foot.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from tiangou.errors import RobotSpecError
from tiangou.transforms import rpy_to_matrix


@dataclass(frozen=True)
class Joint:
    name: str
    kind: str  # revolute | continuous | prismatic | fixed
    parent: str
    child: str
    xyz: np.ndarray  # (3,) origin translation in the parent frame [m]
    rot: np.ndarray  # (3, 3) origin rotation in the parent frame
    axis: np.ndarray  # (3,) unit axis in the joint frame
    lower: float | None
    upper: float | None
    effort: float | None


@dataclass
class UrdfModel:
    path: Path
    name: str
    links: dict[str, float] = field(default_factory=dict)  # link -> mass [kg]
    joints: dict[str, Joint] = field(default_factory=dict)

    @property
    def total_mass(self) -> float:
        return float(sum(self.links.values()))

    def parent_joint(self, link: str) -> Joint | None:
        for j in self.joints.values():
            if j.child == link:
                return j
        return None

    def chain(self, base: str, tip: str) -> list[Joint]:
        """Joints from ``base`` down to link ``tip``, in order from the base."""
        out: list[Joint] = []
        link = tip
        while link != base:
            j = self.parent_joint(link)
            if j is None:
                raise RobotSpecError(f"{self.path}: link {tip!r} is not below base link {base!r}")
            out.append(j)
            link = j.parent
        return out[::-1]


def _optional_float(element: ET.Element | None, name: str) -> float | None:
    """Attribute ``name`` of ``element`` as a float; None when the element or the attribute is absent or empty."""
    text = element.get(name) if element is not None else None
    return float(text) if text else None


def _floats(text: str | None, n: int, default: float = 0.0) -> np.ndarray:
    if not text:
        return np.full(n, default)
    return np.array([float(v) for v in text.split()], dtype=float)


@lru_cache(maxsize=32)
def _parse_cached(path: str, mtime: float) -> UrdfModel:
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise RobotSpecError(f"{path}: cannot read URDF: {exc}") from exc
    model = UrdfModel(Path(path), root.get("name", ""))
    for link in root.findall("link"):
        mass_el = link.find("inertial/mass")
        model.links[link.get("name", "")] = float(mass_el.get("value", 0.0)) if mass_el is not None else 0.0
    for j in root.findall("joint"):
        origin = j.find("origin")
        axis_el = j.find("axis")
        limit = j.find("limit")
        axis = _floats(axis_el.get("xyz") if axis_el is not None else "1 0 0", 3)
        norm = np.linalg.norm(axis)
        model.joints[j.get("name", "")] = Joint(
            name=j.get("name", ""),
            kind=j.get("type", "fixed"),
            parent=j.find("parent").get("link", ""),  # type: ignore[union-attr]
            child=j.find("child").get("link", ""),  # type: ignore[union-attr]
            xyz=_floats(origin.get("xyz") if origin is not None else None, 3),
            rot=rpy_to_matrix(_floats(origin.get("rpy") if origin is not None else None, 3)),
            axis=axis / norm if norm > 0 else axis,
            lower=_optional_float(limit, "lower"),
            upper=_optional_float(limit, "upper"),
            effort=_optional_float(limit, "effort"),
        )
    return model


def parse_urdf(path: str | Path) -> UrdfModel:
    """Parse a URDF file (cached on path and modification time)."""
    p = Path(path).resolve()
    if not p.exists():
        raise RobotSpecError(f"{p}: URDF file does not exist")
    return _parse_cached(str(p), p.stat().st_mtime)
