"""Load capacity: what a robot's joints can carry standing on 4, 3 and 2 legs, and with a payload.

The figures a researcher checks before asking a heavy robot to trot or to carry 40 kg:

- the centre of mass at the default pose (every link's mass at its CoM, by PyBullet's forward kinematics
  on the URDF) and each leg's static share of the weight on four feet;
- per stance (4 legs; 3 legs, each leg lifted in turn; 2 legs, the trot's diagonal pairs), the ground
  forces from the stance QP (:mod:`tiangou.robots.contact_forces`), the joint torques τ = −Jᵀ f at the
  default pose (massless legs), and the largest ratio |τ| / joint limit;
- the largest total weight each stance can carry within the joint limits (torques scale with the weight
  for a fixed centre of mass: W_max = m g / max ratio), and the payload, placed at ``payload_position``
  in the body frame (the base link's origin by default, where the env's ``payload_kg`` goes), that keeps
  every joint ``margin`` below its limit;
- the smallest servo-to-joint gear ratio per joint kind under which each stance holds the robot's own
  weight (and with the payload asked for).

A stance that cannot balance the weight's moment (a centre of mass outside a 3-foot triangle or off a
diagonal's line) says so (``balanced`` false, ``tipping_moment_nm``): a real robot carries that
dynamically, so its torques are a lower bound. Every figure names the actuator reading it was computed
under (:attr:`RobotSpec.actuator_reading`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from tiangou.robots.contact_forces import leg_torques, stance_forces
from tiangou.robots.kinematics import Kinematics, urdf_base_quat
from tiangou.robots.spec import JOINT_KINDS, LEG_ORDER, RobotSpec

G = 9.81
#: stances of the capacity table: name -> stance legs (indices into LEG_ORDER)
STANCES: dict[str, tuple[int, ...]] = {
    "4 legs": (0, 1, 2, 3),
    **{f"3 legs (no {LEG_ORDER[lift]})": tuple(i for i in range(4) if i != lift) for lift in range(4)},
    "2 legs (FR+RL)": (0, 3),
    "2 legs (FL+RR)": (1, 2),
}
#: moments above this [N·m] count as unbalanced
BALANCE_TOL = 1.0


@dataclass(frozen=True)
class MassModel:
    """Total mass [kg] and centre of mass in the x-forward, z-up body frame [m] (3,) at joint angles ``q``."""

    mass: float
    com: np.ndarray


@lru_cache(maxsize=32)
def _mass_model(urdf: str, mtime: float, q: tuple[float, ...], base_quat: tuple[float, ...],
                joint_names: tuple[str, ...]) -> tuple[float, tuple[float, ...]]:
    import pybullet as pb

    client = pb.connect(pb.DIRECT)  # a free base (a fixed one reports zero base mass); nothing is stepped
    try:
        body = pb.loadURDF(urdf, [0, 0, 0], list(base_quat), useFixedBase=False,
                           flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
        index = {pb.getJointInfo(body, j, physicsClientId=client)[1].decode(): j
                 for j in range(pb.getNumJoints(body, physicsClientId=client))}
        for name, angle in zip(joint_names, q, strict=True):
            pb.resetJointState(body, index[name], angle, physicsClientId=client)
        total, moment = 0.0, np.zeros(3)
        for link in range(-1, pb.getNumJoints(body, physicsClientId=client)):
            m = pb.getDynamicsInfo(body, link, physicsClientId=client)[0]
            if link == -1:
                pos = pb.getBasePositionAndOrientation(body, physicsClientId=client)[0]
            else:
                pos = pb.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=client)[0]
            total += m
            moment += m * np.asarray(pos)
        return total, tuple((moment / total).tolist())
    finally:
        pb.disconnect(client)


def mass_model(spec: RobotSpec, q: np.ndarray | None = None) -> MassModel:
    """The robot's mass and centre of mass (body frame) at joint angles ``q`` (12,) (default pose)."""
    from pathlib import Path

    q = spec.default_q if q is None else np.asarray(q, dtype=float)
    path = Path(spec.urdf_path)
    quat = urdf_base_quat(spec, np.array([0.0, 0.0, 0.0, 1.0]))  # the body x-forward, z-up at the origin
    mass, com = _mass_model(str(path), path.stat().st_mtime, tuple(map(float, q)), tuple(map(float, quat)),
                            tuple(spec.joint_names))
    return MassModel(mass, np.asarray(com))


def leg_shares(spec: RobotSpec, model: MassModel | None = None) -> np.ndarray:
    """Each leg's static share of the weight (4,) standing on four feet at the default pose (sums to 1)."""
    model = model or mass_model(spec)
    feet = Kinematics(spec).foot_positions(spec.default_q)[0] - model.com
    f = stance_forces(feet, np.array([0.0, 0.0, model.mass * G])).forces
    return f[:, 2] / f[:, 2].sum()


@dataclass(frozen=True)
class _Legs:
    """Feet (4, 3) [m] and foot Jacobians (4, 3, 3) in the body frame at one pose."""

    feet: np.ndarray
    jac: np.ndarray

    @classmethod
    def at(cls, spec: RobotSpec, q: np.ndarray | None = None) -> _Legs:
        q = spec.default_q if q is None else q
        kin = Kinematics(spec)
        return cls(kin.foot_positions(q)[0], kin.foot_jacobian(q)[0])


def stance_torques(spec: RobotSpec, legs: tuple[int, ...], mass: float, com: np.ndarray,
                   q: np.ndarray | None = None, mu: float = 0.8, at: _Legs | None = None) -> dict[str, Any]:
    """Joint torques (12,) [N·m] holding ``mass`` [kg] with centre of mass ``com`` (body frame) on the feet
    ``legs`` at joint angles ``q`` (default pose), the forces (4, 3) [N] and the unbalanced moment [N·m]."""
    at = at or _Legs.at(spec, q)
    sol = stance_forces(at.feet[list(legs)] - com, np.array([0.0, 0.0, mass * G]), mu=mu)
    forces = np.zeros((4, 3))
    forces[list(legs)] = sol.forces
    tau = leg_torques(at.jac, forces).reshape(12)
    return {"torques": tau, "forces": forces, "tipping_moment": float(np.linalg.norm(sol.moment_residual))}


def _with_payload(model: MassModel, payload: float, position: np.ndarray) -> tuple[float, np.ndarray]:
    mass = model.mass + payload
    return mass, (model.mass * model.com + payload * position) / mass


def _max_ratio(spec: RobotSpec, legs: tuple[int, ...], model: MassModel, payload: float, position: np.ndarray,
               at: _Legs) -> float:
    mass, com = _with_payload(model, payload, position)
    return float(np.max(np.abs(stance_torques(spec, legs, mass, com, at=at)["torques"]) / spec.torque_limits))


def max_payload(spec: RobotSpec, legs: tuple[int, ...], margin: float = 0.0, position: np.ndarray | None = None,
                model: MassModel | None = None, upper: float = 1000.0, at: _Legs | None = None) -> float:
    """The largest payload [kg] at ``position`` (body frame, default the base origin) for which every joint
    stays ``margin`` (a fraction) below its limit on the stance ``legs``; 0 when the robot alone exceeds it."""
    model = model or mass_model(spec)
    at = at or _Legs.at(spec)
    position = np.zeros(3) if position is None else np.asarray(position, dtype=float)
    allowed = 1.0 - margin
    if _max_ratio(spec, legs, model, 0.0, position, at) > allowed:
        return 0.0
    if _max_ratio(spec, legs, model, upper, position, at) <= allowed:
        return upper
    lo, hi = 0.0, upper
    for _ in range(30):  # bisection to ~1e-6 of the bracket
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _max_ratio(spec, legs, model, mid, position, at) <= allowed else (lo, mid)
    return lo


def _kind_needs(tau: np.ndarray, servo: np.ndarray) -> dict[str, float]:
    need = (np.abs(tau) / servo).reshape(4, 3).max(axis=0)
    return {kind: round(float(n), 3) for kind, n in zip(JOINT_KINDS, need, strict=True)}


def load_capacity(spec: RobotSpec, margin: float = 0.2, payload_kg: float = 40.0,
                  payload_position: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> dict[str, Any]:
    """The model card's load block (see module docstring): centre of mass, leg shares, and per stance the peak
    torques per joint kind, the largest ratio to the limit, the weight it can carry, the payload that keeps
    ``margin`` (fraction) in hand, and the gear ratio per joint kind needed for the robot alone and with
    ``payload_kg`` at ``payload_position``."""
    model = mass_model(spec)
    position = np.asarray(payload_position, dtype=float)
    shares = leg_shares(spec, model)
    at = _Legs.at(spec)
    stances = []
    for name, legs in STANCES.items():
        out = stance_torques(spec, legs, model.mass, model.com, at=at)
        tau = out["torques"]
        ratio = float(np.max(np.abs(tau) / spec.torque_limits))
        loaded_mass, loaded_com = _with_payload(model, payload_kg, position)
        loaded = stance_torques(spec, legs, loaded_mass, loaded_com, at=at)["torques"]
        peak = np.abs(tau).reshape(4, 3).max(axis=0)
        stances.append({
            "stance": name,
            "balanced": out["tipping_moment"] <= BALANCE_TOL,
            "tipping_moment_nm": round(out["tipping_moment"], 2),
            **{f"peak_{kind}_nm": round(float(p), 2) for kind, p in zip(JOINT_KINDS, peak, strict=True)},
            "max_torque_ratio": round(ratio, 3),
            "max_weight_kg": round(model.mass / ratio, 1) if ratio > 0 else float("inf"),
            "payload_kg": round(max_payload(spec, legs, 0.0, position, model, at=at), 1),
            "payload_with_margin_kg": round(max_payload(spec, legs, margin, position, model, at=at), 1),
            "transmission_needed": _kind_needs(tau, spec.servo_torque_limits),
            "transmission_needed_with_payload": _kind_needs(loaded, spec.servo_torque_limits),
        })
    return {
        "actuator_reading": spec.actuator_reading,
        "mass_kg": round(model.mass, 3),
        "com_body_m": [round(float(c), 4) for c in model.com],
        "leg_share": {leg: round(float(s), 4) for leg, s in zip(LEG_ORDER, shares, strict=True)},
        "rear_share": round(float(shares[2] + shares[3]), 4),
        "margin": margin,
        "payload_test_kg": payload_kg,
        "payload_position_m": [float(p) for p in position],
        "stances": stances,
    }
