"""Contact consistency (paper Eq. 7): stance feet keep their horizontal target.

For foot i, stance is the source foot's height z < ε (ε = 0.03 m). Eq. 7:

    [x, y]_tar,t = [x, y]_tar,t−1   if stance at t (and at t−1: the foot is already planted)
                   [x, y]_init,t    otherwise

where ``init`` is the unconstrained target of this frame (Eq. 3, after hybrid Z-mapping). At
touchdown the foot is therefore locked where Eq. 3 puts it and stays there until lift-off, so
whatever the source's foot or the geometric transfer does during stance cannot make it slide.

``reference`` (``retarget.cc.reference``) says what "the previous frame positions" of Eq. 7 are:
``previous_target`` (last frame's target, as above) or ``previous_fk`` (last frame's forward-kinematics
foot, Algorithm 1's ``prev_toe_fk``: the foot is held where the assembled clip actually put it, so an IK
residual or a filter lag at touchdown is kept instead of being corrected).
"""

from __future__ import annotations

import numpy as np


class ContactConsistency:
    """Stateful Eq. 7 over the frames of one clip (call :meth:`step` once per frame, in order)."""

    def __init__(self, reference: str = "previous_target") -> None:
        if reference not in ("previous_target", "previous_fk"):
            raise ValueError(f"cc.reference: expected 'previous_target' or 'previous_fk', got {reference!r}")
        self.reference = reference
        self.prev_xy: np.ndarray | None = None  # (4, 2) last frame's target XY [m]
        self.prev_stance = np.zeros(4, dtype=bool)

    def step(self, targets: np.ndarray, stance: np.ndarray, prev_fk: np.ndarray | None = None) -> np.ndarray:
        """Targets (4, 3) [m] with planted feet's XY held; stance: (4,) bool; prev_fk: last frame's FK feet
        (4, 3) [m], the reference under ``previous_fk`` (None on the first frame)."""
        out = np.array(targets, dtype=float, copy=True)
        ref = self.prev_xy
        if self.reference == "previous_fk":
            ref = None if prev_fk is None else np.asarray(prev_fk, dtype=float)[:, :2]
        if ref is not None:
            hold = stance & self.prev_stance
            out[hold, :2] = ref[hold]
        self.prev_xy = out[:, :2].copy()
        self.prev_stance = np.asarray(stance, dtype=bool).copy()
        return out
