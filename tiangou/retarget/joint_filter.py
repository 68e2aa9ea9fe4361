"""Joint low-pass filter (paper Eq. 10) with soft clipping to the joint limits.

    q_t = (1 − η) q_t−1 + η q_t,IK          η = 0.12

A step of size s in the IK solution reaches s(1 − (1 − η)^n) after n frames (78 ms time constant at
100 Hz). ``weight`` (``retarget.jl.weight``) chooses what η weights: ``new`` (as printed) or ``previous``
(q_t = η q_t−1 + (1 − η) q_t,IK: the step reaches s(1 − η^n), 4.7 ms at 100 Hz). The filtered angles
then pass a soft clip: inside ``[lower + m, upper − m]`` they are unchanged; beyond, they are
squashed by tanh into the last margin m, so they approach a limit smoothly and never cross it
(a hard clip would leave a velocity kink exactly where a heavy leg can least afford one).
"""

from __future__ import annotations

import numpy as np


def soft_clip(q: np.ndarray, lower: np.ndarray, upper: np.ndarray, margin: float) -> np.ndarray:
    """Angles q (..., 12) [rad] squashed into [lower, upper] within ``margin`` [rad] of each limit."""
    q = np.asarray(q, dtype=float)
    if margin <= 0:
        return np.clip(q, lower, upper)
    m = np.minimum(margin, 0.5 * (upper - lower))
    hi, lo = upper - m, lower + m
    if q.ndim == 1 and bool(np.all(q <= hi)) and bool(np.all(q >= lo)):
        return q.copy()  # inside the soft band everywhere: unchanged (the common case, per frame)
    out = np.where(q > hi, hi + m * np.tanh((q - hi) / m), q)
    return np.where(q < lo, lo - m * np.tanh((lo - q) / m), out)


class JointLowPass:
    """Stateful Eq. 10 over the frames of one clip (the first frame passes unfiltered)."""

    def __init__(self, eta: float = 0.12, weight: str = "new") -> None:
        if weight not in ("new", "previous"):
            raise ValueError(f"jl.weight: expected 'new' or 'previous', got {weight!r}")
        self.eta = eta if weight == "new" else 1.0 - eta  # the fraction of the new IK solution per frame
        self.q: np.ndarray | None = None

    def step(self, q_ik: np.ndarray) -> np.ndarray:
        """Filtered joint angles [rad] (12,) from this frame's IK solution (12,)."""
        q_ik = np.asarray(q_ik, dtype=float)
        self.q = q_ik.copy() if self.q is None else (1.0 - self.eta) * self.q + self.eta * q_ik
        return self.q.copy()
