"""Write a URDF from a :class:`QuadrupedGeometry` and its robot description (:class:`RobotSpecFile`: names, limits).

Collision and visual shapes are primitives (box trunk, cylinder segments, sphere feet, cylinder
wheels); every inertia follows from its shape and mass, so the model is physically consistent.
Legs: abduction about x, thigh and calf about y; a foot link is fixed at the calf's end. Optional
rotors are fixed links at each joint (they carry mass, not collision). Hub wheels are continuous
joints on the trunk; caster wheels sit on single trailing arms whose revolute joint is sprung by
the simulator (stiffness and damping are in the geometry).
"""

from __future__ import annotations

import math

from tiangou.robots.description import RobotSpecFile
from tiangou.robots.geometry import QuadrupedGeometry

LEG_SIGNS = {"FR": (1, -1), "FL": (1, 1), "RR": (-1, -1), "RL": (-1, 1)}
SIDE_SIGNS = {"R": -1, "L": 1}
HALF_PI = math.pi / 2


def _f(v: float) -> str:
    return f"{v:.6g}"


def _v(*vals: float) -> str:
    return " ".join(_f(v) for v in vals)


def box_inertia(m: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """Principal inertias [kg·m²] of a solid box of mass ``m`` [kg] and sides x, y, z [m]."""
    return m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12


def cylinder_inertia(m: float, r: float, h: float, axis: str) -> tuple[float, float, float]:
    """Principal inertias of a solid cylinder (radius r, length h) along ``axis`` ('x', 'y' or 'z')."""
    side = m * (3 * r * r + h * h) / 12
    along = m * r * r / 2
    return tuple(along if a == axis else side for a in "xyz")  # type: ignore[return-value]


def sphere_inertia(m: float, r: float) -> tuple[float, float, float]:
    i = 0.4 * m * r * r
    return i, i, i


_AXIS_RPY = {"x": (0.0, HALF_PI, 0.0), "y": (HALF_PI, 0.0, 0.0), "z": (0.0, 0.0, 0.0)}


def _shape(kind: str, dims: str, xyz: tuple[float, float, float], rpy: tuple[float, float, float], collide: bool) -> str:
    geom = f"<{kind} {dims}/>"
    origin = f'<origin xyz="{_v(*xyz)}" rpy="{_v(*rpy)}"/>'
    out = f"    <visual>{origin}<geometry>{geom}</geometry></visual>\n"
    if collide:
        out += f"    <collision>{origin}<geometry>{geom}</geometry></collision>\n"
    return out


def _link(name: str, mass: float, com: tuple[float, float, float], inertia: tuple[float, float, float], shapes: str = "") -> str:
    ixx, iyy, izz = inertia
    return (
        f'  <link name="{name}">\n'
        f'    <inertial><origin xyz="{_v(*com)}" rpy="0 0 0"/><mass value="{_f(mass)}"/>'
        f'<inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/></inertial>\n'
        f"{shapes}  </link>\n"
    )


def _joint(name: str, kind: str, parent: str, child: str, xyz: tuple[float, float, float], axis: str = "0 1 0",
           limits: tuple[float, float, float, float] | None = None, damping: float = 0.0, friction: float = 0.0) -> str:
    out = (f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/><child link="{child}"/>\n'
           f'    <origin xyz="{_v(*xyz)}" rpy="0 0 0"/>\n')
    if kind != "fixed":
        out += f'    <axis xyz="{axis}"/>\n'
        out += f'    <dynamics damping="{_f(damping)}" friction="{_f(friction)}"/>\n'
    if limits is not None:
        lo, hi, effort, vel = limits
        out += f'    <limit lower="{_f(lo)}" upper="{_f(hi)}" effort="{_f(effort)}" velocity="{_f(vel)}"/>\n'
    return out + "  </joint>\n"


def _leg(leg: str, g: QuadrupedGeometry, spec: RobotSpecFile, base: str) -> str:
    sx, sy = LEG_SIGNS[leg]
    names = spec.legs[leg]
    abd, thigh_j, calf_j = names.joints
    hip_link, foot_link = names.hip_link, names.foot
    thigh_link, calf_link = f"{leg}_thigh", f"{leg}_calf"
    lo, hi, eff = spec.joint_limits.lower, spec.joint_limits.upper, spec.torque_limits
    vel = (30.0, 30.0, 20.0)
    hx, hy, hz = g.hip_offset
    hip_xyz = (sx * abs(hx), sy * abs(hy), hz)
    thigh_xyz = (0.0, sy * abs(g.thigh_offset_y), 0.0)
    out = ""
    h, t, c, f = g.hip, g.thigh, g.calf, g.foot
    hip_len = max(h.length, 2 * h.radius)
    out += _link(hip_link, h.mass, (0, sy * abs(g.thigh_offset_y) / 2, 0), cylinder_inertia(h.mass, h.radius, hip_len, "y"),
                 _shape("cylinder", f'radius="{_f(h.radius)}" length="{_f(hip_len)}"', (0, sy * abs(g.thigh_offset_y) / 2, 0), _AXIS_RPY["y"], True))
    out += _link(thigh_link, t.mass, (0, 0, -t.length / 2), cylinder_inertia(t.mass, t.radius, t.length, "z"),
                 _shape("cylinder", f'radius="{_f(t.radius)}" length="{_f(t.length)}"', (0, 0, -t.length / 2), (0, 0, 0), True))
    out += _link(calf_link, c.mass, (0, 0, -c.length / 2), cylinder_inertia(c.mass, c.radius, c.length, "z"),
                 _shape("cylinder", f'radius="{_f(c.radius)}" length="{_f(c.length * 0.9)}"', (0, 0, -c.length * 0.45), (0, 0, 0), True))
    out += _link(foot_link, f.mass, (0, 0, 0), sphere_inertia(f.mass, f.radius),
                 _shape("sphere", f'radius="{_f(f.radius)}"', (0, 0, 0), (0, 0, 0), True))
    jd, jf = g.joint_damping, g.joint_friction
    out += _joint(abd, "revolute", base, hip_link, hip_xyz, "1 0 0", (lo[0], hi[0], eff[0], vel[0]), jd, jf)
    out += _joint(thigh_j, "revolute", hip_link, thigh_link, thigh_xyz, "0 1 0", (lo[1], hi[1], eff[1], vel[1]), jd, jf)
    out += _joint(calf_j, "revolute", thigh_link, calf_link, (0, 0, -t.length), "0 1 0", (lo[2], hi[2], eff[2], vel[2]), jd, jf)
    out += _joint(f"{leg}_foot_fixed", "fixed", calf_link, foot_link, (0, 0, -c.length))
    if g.rotor is not None:
        r = g.rotor
        rot_i = cylinder_inertia(r.mass, r.radius, r.length, "y")
        for kind, parent, xyz in (("hip", base, hip_xyz), ("thigh", hip_link, thigh_xyz), ("calf", thigh_link, (0, 0, 0))):
            name = f"{leg}_{kind}_rotor"
            out += _link(name, r.mass, (0, 0, 0), rot_i)
            out += _joint(f"{name}_fixed", "fixed", parent, name, xyz)
    return out


def _wheels(g: QuadrupedGeometry, base: str) -> str:
    out = ""
    for w in g.wheels:
        for side, sy in SIDE_SIGNS.items():
            x, y, z = w.position
            xyz = (x, sy * abs(y), z)
            wheel_i = cylinder_inertia(w.mass, w.radius, w.width, "y")
            wheel_shape = _shape("cylinder", f'radius="{_f(w.radius)}" length="{_f(w.width)}"', (0, 0, 0), _AXIS_RPY["y"], True)
            if w.kind == "hub":
                name = f"{side}_hub_wheel"
                out += _link(name, w.mass, (0, 0, 0), wheel_i, wheel_shape)
                out += _joint(f"{name}_joint", "continuous", base, name, xyz, "0 1 0")
            else:
                s = w.suspension
                assert s is not None
                direction = 1.0 if x >= 0 else -1.0
                arm = f"{side}_caster_arm"
                arm_shape = _shape("box", f'size="{_v(s.length, 0.03, 0.03)}"', (direction * s.length / 2, 0, 0), (0, 0, 0), False)
                out += _link(arm, s.mass, (direction * s.length / 2, 0, 0), box_inertia(s.mass, s.length, 0.03, 0.03), arm_shape)
                out += _joint(f"{arm}_joint", "revolute", base, arm, xyz, "0 1 0", (-s.travel, s.travel, 200.0, 10.0), s.damping)
                name = f"{side}_caster_wheel"
                out += _link(name, w.mass, (0, 0, 0), wheel_i, wheel_shape)
                out += _joint(f"{name}_joint", "continuous", arm, name, (direction * s.length, 0, 0), "0 1 0")
    return out


def build_urdf(name: str, g: QuadrupedGeometry, spec: RobotSpecFile) -> str:
    """The URDF text of robot ``name``."""
    base = spec.base_link
    sx, sy, sz = g.trunk.size
    m = g.trunk_mass()
    trunk = _link(base, m, (0, 0, 0), box_inertia(m, sx, sy, sz),
                  _shape("box", f'size="{_v(sx, sy, sz)}"', (0, 0, 0), (0, 0, 0), True))
    legs = "".join(_leg(leg, g, spec, base) for leg in ("FR", "FL", "RR", "RL"))
    return f'<?xml version="1.0"?>\n<!-- generated by tiangou from conf/robots/{name}.yaml -->\n<robot name="{name}">\n{trunk}{legs}{_wheels(g, base)}</robot>\n'
