"""Root smoothing (paper Eq. 9): EMA of the root position, slerp of its orientation.

    p_t = (1 − α) p_t−1 + α p_t,raw                     α = 0.18
    R_t = slerp(R_t−1, R_t,raw; β)                       β = 0.2

(the slerp written out in Eq. 9 with Ω = acos(R_t−1 · R_t,raw), shortest arc). The first frame is
taken as it is. A step of size s in the raw root therefore decays as s(1 − α)^n after n frames.

``weight`` chooses which value α and β weight (``retarget.rs.weight``): ``new`` (Eq. 9 as printed: the
new raw pose gets α) or ``previous`` (the previous smoothed pose gets α, the raw one 1 − α; a step then
decays as s·α^n, so "smaller values ensure a quick response" holds). At 100 Hz α = 0.18 is a 50 ms time
constant under ``new`` and 6 ms under ``previous``; the constants are per frame, so the lag in seconds
grows as the rate falls.
"""

from __future__ import annotations

import numpy as np

from tiangou.transforms import slerp


class RootSmoothing:
    """Stateful Eq. 9 over the frames of one clip."""

    def __init__(self, alpha: float = 0.18, beta: float = 0.2, weight: str = "new") -> None:
        if weight not in ("new", "previous"):
            raise ValueError(f"rs.weight: expected 'new' or 'previous', got {weight!r}")
        # the fraction of the new raw pose taken per frame
        self.alpha = alpha if weight == "new" else 1.0 - alpha
        self.beta = beta if weight == "new" else 1.0 - beta
        self.pos: np.ndarray | None = None
        self.quat: np.ndarray | None = None

    def step(self, pos: np.ndarray, quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Smoothed root position [m] (3,) and orientation (x, y, z, w) (4,) from the raw ones."""
        pos = np.asarray(pos, dtype=float)
        quat = np.asarray(quat, dtype=float)
        if self.pos is None or self.quat is None:
            self.pos, self.quat = pos.copy(), quat / np.linalg.norm(quat)
        else:
            self.pos = (1.0 - self.alpha) * self.pos + self.alpha * pos
            self.quat = slerp(self.quat, quat, self.beta)
        return self.pos.copy(), self.quat.copy()
