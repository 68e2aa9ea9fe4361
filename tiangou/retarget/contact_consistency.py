"""Contact consistency (paper Eq. 7): stance feet keep their horizontal target.

For foot i, stance is the source foot's height z < ε (ε = 0.03 m). Eq. 7:

    [x, y]_tar,t = [x, y]_tar,t−1   if stance at t (and at t−1: the foot is already planted)
                   [x, y]_init,t    otherwise

where ``init`` is the unconstrained target of this frame (Eq. 3, after hybrid Z-mapping). At
touchdown the foot is therefore locked where Eq. 3 puts it and stays there until lift-off, so
whatever the source's foot or the geometric transfer does during stance cannot make it slide.
"""

from __future__ import annotations

import numpy as np


class ContactConsistency:
    """Stateful Eq. 7 over the frames of one clip (call :meth:`step` once per frame, in order)."""

    def __init__(self) -> None:
        self.prev_xy: np.ndarray | None = None  # (4, 2) last frame's target XY [m]
        self.prev_stance = np.zeros(4, dtype=bool)

    def step(self, targets: np.ndarray, stance: np.ndarray) -> np.ndarray:
        """Targets (4, 3) [m] with planted feet's XY held; stance: (4,) bool."""
        out = np.array(targets, dtype=float, copy=True)
        if self.prev_xy is not None:
            hold = stance & self.prev_stance
            out[hold, :2] = self.prev_xy[hold]
        self.prev_xy = out[:, :2].copy()
        self.prev_stance = np.asarray(stance, dtype=bool).copy()
        return out
