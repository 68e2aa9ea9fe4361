"""The gait programme as a function of time: which gait, which legs in stance, what command.

The programme is laid out in advance (:class:`GaitProgramme`): each gait occupies a whole number of
its own cycles, so the contact schedule is a pure function of time and the MPC can look ahead
across a gait change. Each new gait starts at the phase of its cycle whose contact state best
continues the previous gait's (:func:`_matched_phase`), so no leg is made to touch down early in
the middle of its swing or to lift off just after landing. Commands blend linearly into each new gait's over ``ramp_s`` so the body is
not jerked at a transition.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tiangou.go1.config import GaitsConfig, GaitSpec


@dataclass(frozen=True)
class Segment:
    """One gait of the programme: ``[start, end)`` [s]."""

    name: str
    spec: GaitSpec
    start: float
    end: float
    phase0: float = 0.0  # phase of the gait cycle at ``start`` [cycles]


def _leg_state(spec: GaitSpec, phase: float) -> tuple[np.ndarray, np.ndarray]:
    """(stance (4,) bool, progress in the stance or swing (4,)) of ``spec`` at cycle phase ``phase``."""
    rel = (phase - np.asarray(spec.offsets)) % 1.0
    if spec.duty >= 1.0:
        return np.ones(4, bool), np.ones(4)  # a stand's stance is always complete: any leg may lift
    stance = rel < spec.duty - 1e-12
    return stance, np.where(stance, rel / spec.duty, (rel - spec.duty) / (1.0 - spec.duty))


def _matched_phase(old: GaitSpec, old_phase: float, new: GaitSpec, steps: int = 40) -> float:
    """Start phase [cycles] of ``new`` that best continues ``old`` ending at ``old_phase``.

    Cost per leg: a swing cut into a stance costs its unfinished swing (twice: an early touchdown
    meets the ground with the foot still moving); a stance cut into a swing costs its unfinished
    stance plus how far into the swing it would jump; a swing continued as a swing costs the jump
    of its progress. Ties keep the smaller phase (0 when nothing is gained).
    """
    s_o, p_o = _leg_state(old, old_phase)
    best, best_cost = 0.0, np.inf
    for phi in np.arange(steps) / steps:
        s_n, p_n = _leg_state(new, phi)
        cost = np.where(s_o & s_n, 0.0,
               np.where(~s_o & s_n, 2.0 * (1.0 - p_o),
               np.where(s_o & ~s_n, (1.0 - p_o) + p_n, np.abs(p_o - p_n)))).sum()
        if cost < best_cost - 1e-9:
            best, best_cost = float(phi), cost
    return best


class GaitProgramme:
    """The sequence of gaits, with contact schedule, swing phase and command at any time ``t`` [s]."""

    def __init__(self, cfg: GaitsConfig, gaits: list[str] | None = None, seconds: float | None = None):
        names = list(gaits) if gaits else list(cfg.sequence)
        for name in names:
            if name not in cfg.gaits:
                from tiangou.errors import ConfigError

                raise ConfigError(f"gaits: unknown gait {name!r} (known: {', '.join(cfg.gaits)})")
        seconds = seconds if seconds is not None else cfg.seconds
        self.ramp_s = cfg.physics.ramp_s
        self.segments: list[Segment] = []
        t = 0.0
        if cfg.start_stand_s > 0:
            stand = GaitSpec(period=0.5, duty=1.0, offsets=(0, 0, 0, 0), seconds=cfg.start_stand_s)
            self.segments.append(Segment("Stand", stand, 0.0, cfg.start_stand_s))
            t = cfg.start_stand_s
        for name in names:
            spec = cfg.gaits[name]
            dur = seconds if seconds is not None else spec.seconds
            cycles = max(1, int(np.ceil(dur / spec.period - 1e-9)))
            # whole cycles: the previous gait ends at its own start phase
            phase0 = _matched_phase(self.segments[-1].spec, self.segments[-1].phase0, spec) if self.segments else 0.0
            self.segments.append(Segment(name, spec, t, t + cycles * spec.period, phase0))
            t += cycles * spec.period
        self.duration = t
        self._starts = np.array([s.start for s in self.segments])

    def segment_index(self, t: float) -> int:
        return int(np.clip(np.searchsorted(self._starts, t, side="right") - 1, 0, len(self.segments) - 1))

    def segment(self, t: float) -> Segment:
        return self.segments[self.segment_index(t)]

    def leg_phase(self, t: float) -> tuple[np.ndarray, np.ndarray, GaitSpec]:
        """Per-leg (stance flag (4,) bool, progress in the current stance or swing (4,) in [0, 1))."""
        seg = self.segment(t)
        spec = seg.spec
        phase = (seg.phase0 + (t - seg.start) / spec.period) % 1.0
        rel = (phase - np.asarray(spec.offsets)) % 1.0
        stance = rel < spec.duty - 1e-12
        if spec.duty >= 1.0:
            return np.ones(4, bool), np.zeros(4), spec
        progress = np.where(stance, rel / spec.duty, (rel - spec.duty) / (1.0 - spec.duty))
        return stance, progress, spec

    def contact_table(self, t: float, steps: int, dt: float) -> np.ndarray:
        """Planned stance flags over the MPC horizon, shape (steps, 4), sampled at t + (k + 0.5) dt."""
        return np.array([self.leg_phase(t + (k + 0.5) * dt)[0] for k in range(steps)])

    def command(self, t: float) -> np.ndarray:
        """Body-frame command (vx [m/s], vy [m/s], yaw rate [rad/s]), blended at gait changes."""
        i = self.segment_index(t)
        seg = self.segments[i]
        new = np.array([seg.spec.vx, seg.spec.vy, seg.spec.yaw_rate])
        if i == 0 or self.ramp_s <= 0:
            return new
        prev = self.segments[i - 1].spec
        old = np.array([prev.vx, prev.vy, prev.yaw_rate])
        w = min(1.0, (t - seg.start) / self.ramp_s)
        return old + w * (new - old)

    def swing_time(self, spec: GaitSpec) -> float:
        return (1.0 - spec.duty) * spec.period

    def stance_time(self, spec: GaitSpec) -> float:
        return spec.duty * spec.period
