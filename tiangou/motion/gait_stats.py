"""Measured contact schedule of a clip: duty factor and touchdown phase offsets per gait.

For the frames of one gait (after ``skip`` seconds of transition), each leg's duty factor is its
stance fraction; the cycle period is the median interval between the front-right foot's
touchdowns; a leg's phase offset is the circular mean of (its touchdowns − FR's) / period, in
cycles [0, 1). A gait with no touchdowns (a stand) has offsets None.
"""

from __future__ import annotations

import numpy as np

from tiangou.motion.clip import MotionClip


def touchdowns(contact: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Times [s] where a stance flag sequence (T,) goes from swing to stance."""
    idx = np.flatnonzero(~contact[:-1] & contact[1:]) + 1
    return t[idx]


def debounce(contacts: np.ndarray, t: np.ndarray, min_gap: float = 0.04) -> np.ndarray:
    """Stance flags (T, 4) with swing gaps shorter than ``min_gap`` [s] filled (a foot bouncing on touchdown)."""
    out = contacts.copy()
    for leg in range(out.shape[1]):
        c = out[:, leg]
        ups = np.flatnonzero(c[:-1] & ~c[1:]) + 1  # lift-offs
        for start in ups:
            stop = start + np.argmax(c[start:]) if c[start:].any() else len(c)
            if stop < len(c) and t[stop] - t[start - 1] <= min_gap + 1e-9:
                c[start:stop] = True
    return out


def schedule(contacts: np.ndarray, t: np.ndarray) -> dict:
    """{"duty": [4], "period": s or None, "offsets": [4] or None} of stance flags (T, 4) at times t (T,)."""
    contacts = debounce(np.asarray(contacts, bool), t)
    duty = contacts.mean(axis=0)
    tds = [touchdowns(contacts[:, i], t) for i in range(4)]
    if min(len(x) for x in tds) < 2:
        return {"duty": duty.round(3).tolist(), "period": None, "offsets": None}
    period = float(np.median(np.diff(tds[0])))
    offsets = []
    for i in range(4):
        # each touchdown of leg i against the latest FR touchdown before it
        ref = tds[0]
        prior = ref[np.clip(np.searchsorted(ref, tds[i], side="right") - 1, 0, len(ref) - 1)]
        phase = ((tds[i] - prior) / period) % 1.0
        ang = np.angle(np.mean(np.exp(2j * np.pi * phase)))
        offsets.append(round(float((ang / (2 * np.pi)) % 1.0), 3))
    return {"duty": duty.round(3).tolist(), "period": round(period, 4), "offsets": offsets}


def gait_schedules(clip: MotionClip, skip: float = 0.5) -> dict[str, dict]:
    """Per gait label: the measured schedule, frames and duration [s] (first ``skip`` s of each run left out)."""
    out = {}
    for g in clip.gaits:
        part = clip.select_gait(g)
        keep = part.t >= part.t[0] + min(skip, 0.5 * part.duration)
        stats = schedule(part.contacts[keep], part.t[keep])
        stats.update({"frames": int(len(part)), "seconds": round(part.duration, 3)})
        out[g] = stats
    return out


def phase_error(measured: float, planned: float) -> float:
    """Circular distance [cycles] between two phases."""
    d = (measured - planned) % 1.0
    return float(min(d, 1.0 - d))
