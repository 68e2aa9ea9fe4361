"""Foot targets by geometric transfer (paper Eq. 3) and the offset between two robots.

Eq. 3: ``p_toe,tar = p_hip,tar + (p_toe,src − p_hip,src) + Δoffset``.

Δoffset holds what differs between the robots' legs: it is the difference of their *nominal*
hip→toe vectors (feet at the default pose, base frame), rotated with the target root. With
``leg_scale`` k the source leg vector is scaled first and Δoffset = nominal_tar − k·nominal_src,
so a source standing at its default pose always maps onto the target standing at its own.

How a 0.426 m Go1 leg maps onto a 0.60 m Tiangou leg with the default k = 1: the nominal vectors
are (0, ∓0.08, −0.265) m for Go1 and (0, ∓0.08, −0.47) m for Tiangou (both at their default pose),
so Δoffset ≈ (0, 0, −0.205) m: the target stands taller by that much (the root is raised by the
standing-height difference, 0.215 m, see :mod:`tiangou.retarget.root_pose`) while every step length, swing height and
lateral excursion of the source is kept in metres. k = 0.60/0.426 would scale steps and swing
heights too (a stride Tiangou's 1.1 m body does not need and its slow heavy legs struggle with).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tiangou.robots.kinematics import Kinematics


@dataclass(frozen=True)
class LegMapping:
    """Geometry that Eq. 3 needs, computed once per (source, target) pair.

    target_hips: target hip positions in its base frame [m], (4, 3);
    offset: Δoffset in the target base frame [m], (4, 3); leg_scale: k (dimensionless);
    height_offset: target minus source standing height [m];
    source_ground, target_ground: foot-origin height of a foot resting on flat ground [m] (the radii).
    """

    target_hips: np.ndarray
    offset: np.ndarray
    leg_scale: float
    height_offset: float
    source_ground: float
    target_ground: float

    @classmethod
    def between(cls, source: Kinematics, target: Kinematics, leg_scale: float = 1.0) -> LegMapping:
        def nominal(kin: Kinematics) -> np.ndarray:
            return kin.foot_positions(kin.spec.default_q)[0] - kin.hip_positions

        offset = nominal(target) - leg_scale * nominal(source)
        return cls(target.hip_positions.copy(), offset, float(leg_scale),
                   target.standing_height() - source.standing_height(),
                   source.spec.foot_radius, target.spec.foot_radius)


def foot_targets(mapping: LegMapping, base_pos: np.ndarray, base_rot: np.ndarray, src_toes: np.ndarray,
                 src_hips: np.ndarray) -> np.ndarray:
    """Eq. 3 for one frame: target foot positions [m], shape (4, 3).

    base_pos (3,) and base_rot (3, 3): target base pose; src_toes, src_hips: source markers (4, 3).
    """
    tar_hips = base_pos + mapping.target_hips @ base_rot.T
    return tar_hips + mapping.leg_scale * (src_toes - src_hips) + mapping.offset @ base_rot.T
