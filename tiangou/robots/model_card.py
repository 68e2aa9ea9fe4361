"""A robot's model card: the figures a researcher checks before trusting a model."""

from __future__ import annotations

from typing import Any

from tiangou.robots.geometry import legged_length_extension
from tiangou.robots.kinematics import Kinematics, body_leg_ratio, leg_length
from tiangou.robots.spec import RobotSpec
from tiangou.robots.urdf_model import parse_urdf


def model_card(spec: RobotSpec, load_margin: float = 0.2, payload_kg: float = 40.0) -> dict[str, Any]:
    """Mass [kg], body/leg ratio, standing height [m], joints with limits [rad] and torques [N·m], and the load
    capacity (:func:`tiangou.robots.load.load_capacity`: ``load_margin`` and the ``payload_kg`` test)."""
    from tiangou.robots.load import load_capacity

    urdf = parse_urdf(spec.urdf_path)
    kin = Kinematics(spec)
    joints = [
        {"name": n, "lower": float(lo), "upper": float(hi), "torque_limit": float(t), "default": float(d),
         "transmission": float(r)}
        for n, lo, hi, t, d, r in zip(spec.joint_names, spec.q_lower, spec.q_upper, spec.torque_limits, spec.default_q,
                                      spec.transmission, strict=True)
    ]
    card: dict[str, Any] = {
        "name": spec.name,
        "description": spec.model.description,
        "urdf": str(spec.urdf_path),
        "mass_kg": round(urdf.total_mass, 4),
        "body_leg_ratio": round(body_leg_ratio(spec), 4),
        "leg_length_m": round(leg_length(spec), 4),
        "standing_height_m": round(kin.standing_height(), 4),
        "kp": spec.kp,
        "kd": spec.kd,
        "foot_radius_m": spec.foot_radius,
        "joints": joints,
        "reference_figures": dict(spec.model.reference_figures),
        "load": load_capacity(spec, load_margin, payload_kg),
    }
    if spec.model.build is not None and spec.model.build.wheels:
        card["wheels"] = [f"{w.kind} x2 (r={w.radius} m, {w.mass} kg each)" for w in spec.model.build.wheels]
        card["legged_length_extension_m"] = round(legged_length_extension(spec.model.build), 4)
    return card
