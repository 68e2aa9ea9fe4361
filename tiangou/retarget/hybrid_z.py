"""Hybrid Z-mapping (paper Eq. 8): stance feet keep their height, swing feet follow the source's.

Eq. 8 chooses the foot's target height by phase:

    z_tar = z_init + Δz   in stance (z_src < ε)
            z_src         in swing

The paper leaves ``z_init`` and the increment Δz = z_src − z_src,hip loosely defined; this is how
they are read here, so that the component does what the text says ("locks the feet's vertical
positions upon contact"):

- swing: the source foot's absolute height above the ground, ``z_src − r_src + r_tar`` (the foot
  radii shift the foot-origin height so a touching source foot maps onto a touching target foot).
  Unlike Eq. 3's hip-relative height, this is not amplified when the source pitches or rolls:
  Tiangou's hips sit 0.55 m from its centre against Go1's 0.19 m, so a 0.05 rad pitch moves an
  Eq. 3 foot target by ≈1.8 cm vertically.
- stance: the height at touchdown, ``z_init`` (that same ground-referenced height on the first
  stance frame), held: the hip-relative increment Δz of a planted foot is exactly what the body's
  motion over it produces, so adding it back on top of the locked height would move it again.

That is ``mode = touchdown_height`` (``retarget.hz.mode``, the platform's default). ``hip_increment``
reads Eq. 8 as printed: in stance, z_init + Δz, with Δz = z_src − z_src,hip taken as its change since
touchdown (the printed Δz itself is minus the leg's height, ≈ −0.27 m on Go1, and would put the foot that
far below the ground): z_tar = z_init + (Δz_t − Δz_touchdown). A planted source foot under a body that rises
by h then gets a target h lower.
"""

from __future__ import annotations

import numpy as np


class HybridZ:
    """Stateful Eq. 8 over the frames of one clip (call :meth:`step` once per frame, in order).

    source_ground / target_ground: foot-origin height of a foot resting on flat ground [m].
    """

    def __init__(self, source_ground: float, target_ground: float, mode: str = "touchdown_height") -> None:
        if mode not in ("touchdown_height", "hip_increment"):
            raise ValueError(f"hz.mode: expected 'touchdown_height' or 'hip_increment', got {mode!r}")
        self.mode = mode
        self.shift = target_ground - source_ground
        self.z_init = np.zeros(4)
        self.dz_init = np.zeros(4)
        self.prev_stance = np.zeros(4, dtype=bool)

    def step(self, targets: np.ndarray, src_toe_z: np.ndarray, stance: np.ndarray,
             src_hip_z: np.ndarray | None = None) -> np.ndarray:
        """Targets (4, 3) [m] with Eq. 8 heights; src_toe_z, src_hip_z: source foot and hip heights (4,) [m]
        (the hips only under ``hip_increment``); stance: (4,) bool."""
        out = np.array(targets, dtype=float, copy=True)
        absolute = np.asarray(src_toe_z, dtype=float) + self.shift
        touchdown = stance & ~self.prev_stance
        self.z_init = np.where(touchdown, absolute, self.z_init)
        z_stance = self.z_init
        if self.mode == "hip_increment":
            if src_hip_z is None:
                raise ValueError("hz.mode hip_increment needs the source hip heights")
            dz = np.asarray(src_toe_z, dtype=float) - np.asarray(src_hip_z, dtype=float)
            self.dz_init = np.where(touchdown, dz, self.dz_init)
            z_stance = self.z_init + (dz - self.dz_init)
        out[:, 2] = np.where(stance, z_stance, absolute)
        self.prev_stance = np.asarray(stance, dtype=bool).copy()
        return out
