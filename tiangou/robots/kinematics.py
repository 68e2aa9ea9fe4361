"""Batched forward kinematics of feet and the 19 retargeting markers, in numpy.

Markers (paper §III-B), shape (..., 19, 3), in this order: for each leg FR, FL, RR, RL the hip
(abduction joint), thigh (thigh joint), knee (calf joint) and toe (foot link origin) = 16, then the
body centre, head and tail. Positions are in the world frame when a base pose is given, else in
the base (body) frame, see Frames below. The chains come from the robot's URDF, so a user-supplied robot works the same.

Frames. A world base pose (``base_pos``, ``base_quat``) is the pose of the URDF base link, as a
simulator of that URDF logs it (and as :class:`~tiangou.motion.clip.MotionClip` keeps it). "Base
frame" results (no base pose given: ``foot_positions(q)``, ``markers(q)``, ``hip_positions``,
``standing_height``, ``foot_jacobian``, :func:`body_leg_ratio`, :func:`leg_length`) are in the
platform's x-forward, z-up *body frame*: the chain starts at the spec's R_c
(:attr:`RobotSpec.base_rotation`, identity unless the YAML declares ``base_rotation``) instead of the
identity. The body markers are declared in the body frame, so in the world they turn with the body
orientation R(base_quat) · R_cᵀ (:func:`body_quat`); :func:`urdf_base_quat` maps back. For a robot
without ``base_rotation`` every result is what it would be without this convention.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from tiangou.errors import RobotSpecError
from tiangou.robots.spec import LEG_ORDER, RobotSpec
from tiangou.robots.urdf_model import parse_urdf
from tiangou.transforms import axis_angle_matrix, quat_conjugate, quat_multiply, quat_to_matrix

MARKER_NAMES: list[str] = [f"{leg}_{part}" for leg in LEG_ORDER for part in ("hip", "thigh", "knee", "toe")] + [
    "centre", "head", "tail"
]


@dataclass(frozen=True)
class _Step:
    xyz: np.ndarray
    rot: np.ndarray
    axis: np.ndarray
    q_index: int | None  # index into the 12-vector, None for fixed joints
    marker: int | None  # 0 hip, 1 thigh, 2 knee; None otherwise


class Kinematics:
    """Forward kinematics of a :class:`RobotSpec`'s legs."""

    def __init__(self, spec: RobotSpec):
        self.spec = spec
        urdf = parse_urdf(spec.urdf_path)
        self.chains: list[list[_Step]] = []
        for li, leg in enumerate(LEG_ORDER):
            legspec = spec.model.legs[leg]
            steps = []
            for j in urdf.chain(spec.model.base_link, legspec.foot):
                if j.name in legspec.joints:
                    k = legspec.joints.index(j.name)
                    steps.append(_Step(j.xyz, j.rot, j.axis, 3 * li + k, k))
                elif j.kind == "fixed":
                    steps.append(_Step(j.xyz, j.rot, j.axis, None, None))
                else:
                    raise RobotSpecError(f"{spec.source}: joint {j.name!r} on leg {leg} is actuated but not named in legs.{leg}.joints")
            self.chains.append(steps)

    def _walk(self, q: np.ndarray, base_pos: np.ndarray | None, base_quat: np.ndarray | None) -> np.ndarray:
        """Positions (B, 4, 4, 3): per leg hip, thigh, knee, toe.

        ``base_quat`` is the URDF base link's world orientation; without it the chain starts at R_c
        (:attr:`RobotSpec.base_rotation`), i.e. the result is in the x-forward, z-up body frame.
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        if q.shape[-1] != 12:
            raise ValueError(f"q: expected shape (..., 12), got {q.shape}")
        b = q.shape[0]
        base_r = quat_to_matrix(np.broadcast_to(base_quat, (b, 4))) if base_quat is not None else np.broadcast_to(self.spec.base_rotation, (b, 3, 3))
        base_p = np.broadcast_to(base_pos, (b, 3)).astype(float) if base_pos is not None else np.zeros((b, 3))
        out = np.empty((b, 4, 4, 3))
        for li, steps in enumerate(self.chains):
            r, p = base_r, base_p
            for s in steps:
                p = p + np.einsum("bij,j->bi", r, s.xyz)
                r = r @ s.rot
                if s.q_index is not None:
                    out[:, li, s.marker] = p
                    r = r @ axis_angle_matrix(s.axis, q[:, s.q_index])
            out[:, li, 3] = p
        return out

    def foot_positions(self, q: np.ndarray, base_pos: np.ndarray | None = None, base_quat: np.ndarray | None = None) -> np.ndarray:
        """Foot-link origins [m], shape (B, 4, 3), for joint angles q (B, 12) [rad].

        ``base_pos`` (B, 3) [m] and ``base_quat`` (B, 4) (x, y, z, w), the URDF base link's world
        pose, give world coordinates; without them the result is in the x-forward, z-up body frame.
        """
        return self._walk(q, base_pos, base_quat)[:, :, 3]

    def markers(self, q: np.ndarray, base_pos: np.ndarray | None = None, base_quat: np.ndarray | None = None) -> np.ndarray:
        """The 19 markers [m], shape (B, 19, 3) (order: :data:`MARKER_NAMES`).

        With ``base_quat`` (the URDF base link's) the body markers turn with R(base_quat) · R_cᵀ;
        without a base pose everything is in the x-forward, z-up body frame.
        """
        legs = self._walk(q, base_pos, base_quat).reshape(-1, 16, 3)
        b = legs.shape[0]
        body = self.spec.body_markers  # (3, 3) in the body frame
        if base_quat is not None:
            r = quat_to_matrix(np.broadcast_to(base_quat, (b, 4)))
            if self.spec.has_base_rotation:
                r = r @ self.spec.base_rotation.T
            body = np.einsum("bij,mj->bmi", r, body)
        else:
            body = np.broadcast_to(body, (b, 3, 3))
        if base_pos is not None:
            body = body + np.broadcast_to(base_pos, (b, 3))[:, None, :]
        return np.concatenate([legs, body], axis=1)

    def foot_jacobian(self, q: np.ndarray, eps: float = 1e-6) -> np.ndarray:
        """Jacobians d(foot position in body frame)/d(leg joints), shape (B, 4, 3, 3), by central differences."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        jac = np.empty((q.shape[0], 4, 3, 3))
        for k in range(3):
            dq = np.zeros(12)
            dq[k::3] = eps
            diff = (self.foot_positions(q + dq) - self.foot_positions(q - dq)) / (2 * eps)
            jac[:, :, :, k] = diff
        return jac

    @cached_property
    def hip_positions(self) -> np.ndarray:
        """Abduction-joint positions in the body frame [m], shape (4, 3) (they do not depend on q)."""
        return self._walk(np.zeros((1, 12)), None, None)[0, :, 0]

    def standing_height(self, q: np.ndarray | None = None) -> float:
        """Base height [m] above flat ground with all feet down at joint angles q (default pose).

        Measured along the body frame's z (the robot standing x-forward, z-up).
        """
        q = self.spec.default_q if q is None else q
        feet = self.foot_positions(q)[0]
        return float(-feet[:, 2].min() + self.spec.foot_radius)


def body_quat(spec: RobotSpec, urdf_base_quat: np.ndarray) -> np.ndarray:
    """World orientation (..., 4) (x, y, z, w) of the x-forward, z-up body: R(q) · R_cᵀ.

    ``urdf_base_quat`` (..., 4): the URDF base link's world orientation (what a clip keeps). For a
    robot without ``base_rotation`` it is returned unchanged (as a float array).
    """
    q = np.array(urdf_base_quat, dtype=float)
    if not spec.has_base_rotation:
        return q
    return quat_multiply(q, quat_conjugate(np.broadcast_to(spec.base_quat_offset, q.shape)))


def urdf_base_quat(spec: RobotSpec, body_quat: np.ndarray) -> np.ndarray:
    """World orientation (..., 4) (x, y, z, w) of the URDF base link given the body's: R(q) · R_c.

    The inverse of :func:`body_quat`: what to give a simulator of the URDF (or a clip) when the
    x-forward, z-up body has orientation ``body_quat`` (..., 4).
    """
    q = np.array(body_quat, dtype=float)
    if not spec.has_base_rotation:
        return q
    return quat_multiply(q, np.broadcast_to(spec.base_quat_offset, q.shape))


def body_leg_ratio(spec: RobotSpec) -> float:
    """Body/leg ratio: front-to-rear hip distance ÷ (thigh + calf length).

    Thigh and calf lengths are measured on the URDF (thigh joint → calf joint → foot), and the
    hip distance between the front-right and rear-right abduction joints. Go1 gives ≈0.88 by this
    definition (the paper quotes 0.97 without saying how it measured); Tiangou is built to 1.83.
    """
    kin = Kinematics(spec)
    walk = kin._walk(np.zeros((1, 12)), None, None)[0]  # (4 legs, 4 markers, 3)
    hip_distance = float(np.linalg.norm(walk[0, 0] - walk[2, 0]))
    thigh = float(np.linalg.norm(walk[0, 2] - walk[0, 1]))
    calf = float(np.linalg.norm(walk[0, 3] - walk[0, 2]))
    return hip_distance / (thigh + calf)


def leg_length(spec: RobotSpec) -> float:
    """Thigh + calf length [m] of the front-right leg."""
    walk = Kinematics(spec)._walk(np.zeros((1, 12)), None, None)[0]
    return float(np.linalg.norm(walk[0, 2] - walk[0, 1]) + np.linalg.norm(walk[0, 3] - walk[0, 2]))
