"""The robot agent's view of its state link (:class:`LinkStats`), written to ``tiangou robot-agent --report``."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass
class LinkStats:
    """How the robot's joint state reached the loop: messages, the longest wait between two as the agent
    handled them (wall clock, as the watchdog sees it) and when; the longest turn of the agent's own loop (a
    wait it caused itself: loading a pushed policy, a busy machine; the queued state is handled after it, so
    a state gap no longer than that turn was not the robot's silence); every entry into damping and why."""

    messages: int = 0
    max_gap_s: float = 0.0
    max_gap_at: float | None = None
    max_turn_s: float = 0.0
    max_turn_at: float | None = None
    trips: list[tuple[float, str]] = field(default_factory=list)
    _last: float | None = field(default=None, repr=False)
    _last_turn: float | None = field(default=None, repr=False)

    def arrived(self, t: float) -> None:
        if self._last is not None and t - self._last > self.max_gap_s:
            self.max_gap_s, self.max_gap_at = t - self._last, t
        self._last = t
        self.messages += 1

    def turn(self, t: float) -> None:
        """A turn of the loop starts at ``t``."""
        if self._last_turn is not None and t - self._last_turn > self.max_turn_s:
            self.max_turn_s, self.max_turn_at = t - self._last_turn, t
        self._last_turn = t

    def to_dict(self, t0: float | None = None) -> dict[str, Any]:
        """Plain data; times relative to ``t0`` (the agent's start) when given."""
        def rel(t: float | None) -> float | None:
            return None if t is None else round(t - (t0 or 0.0), 4)

        return {"state_messages": self.messages, "max_state_gap_s": round(self.max_gap_s, 4),
                "max_state_gap_at_s": rel(self.max_gap_at),
                "max_loop_turn_s": round(self.max_turn_s, 4), "max_loop_turn_at_s": rel(self.max_turn_at),
                "damping": [{"t_s": rel(t), "reason": r} for t, r in self.trips]}
