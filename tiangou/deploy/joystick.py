"""``rc_command`` from a script of timed commands or from the keyboard (``tiangou joystick``).

A script is comma-separated ``SECONDS:ACTION[=STICK]`` segments, played in order, e.g.
``"3:forward,3:backward,2:left,2:right,2:stand"``. Actions: ``forward``/``backward`` (left stick y
= ±STICK), ``left``/``right`` (turn: right stick x = ∓STICK), ``stand`` (sticks centred) and
``stop`` (the stop switch on: the agent damps). STICK is in [0, 1], default 1 — the agent scales it
by ``deploy.agent.joystick`` (forward 0.9 m/s, backward 0.8 m/s, yaw 1.0 rad/s at full stick).

Keyboard: w/s forward/backward, a/d turn left/right, space stand, x stop, q quit (each key holds
until the next).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

from tiangou.deploy.wire import RC_COMMAND, rc_message
from tiangou.errors import ConfigError

if TYPE_CHECKING:
    from tiangou.deploy.lcm_types import rc_command_lcmt

ACTIONS = ("forward", "backward", "left", "right", "stand", "stop")


@dataclass(frozen=True)
class Segment:
    seconds: float
    action: str
    stick: float = 1.0

    def message(self, stop_switch: str = "left_upper_switch") -> rc_command_lcmt:
        s = self.stick
        forward = s if self.action == "forward" else -s if self.action == "backward" else 0.0
        turn = -s if self.action == "left" else s if self.action == "right" else 0.0
        return rc_message(forward=forward, turn=turn, stop=self.action == "stop", stop_switch=stop_switch)


def parse_script(text: str) -> list[Segment]:
    """Segments of a script (module docstring); errors name the segment and what was expected."""
    out = []
    for n, part in enumerate(p.strip() for p in text.split(",") if p.strip()):
        try:
            secs, rest = part.split(":", 1)
            action, _, stick = rest.partition("=")
            seg = Segment(float(secs), action.strip().lower(), float(stick) if stick else 1.0)
        except ValueError:
            raise ConfigError(f"joystick script segment {n + 1} {part!r}: expected SECONDS:ACTION[=STICK]") from None
        if seg.action not in ACTIONS:
            raise ConfigError(f"joystick script segment {n + 1} {part!r}: action must be one of {', '.join(ACTIONS)}")
        if seg.seconds <= 0 or not 0 <= seg.stick <= 1:
            raise ConfigError(f"joystick script segment {n + 1} {part!r}: seconds > 0 and 0 <= STICK <= 1")
        out.append(seg)
    if not out:
        raise ConfigError("joystick script is empty")
    return out


class Timed(Protocol):
    """A segment of a timed sequence: this script's :class:`Segment`, or the evaluation's command segment
    (:class:`tiangou.evaluate.config.CommandSegment`)."""

    @property
    def seconds(self) -> float: ...


T = TypeVar("T", bound=Timed)


def segment_at(segments: Sequence[T], t: float) -> T | None:
    """The segment playing ``t`` seconds into ``segments`` (None after their end); the segments are
    of one kind, and the one returned is of that kind."""
    for seg in segments:
        if t < seg.seconds:
            return seg
        t -= seg.seconds
    return None


def play(lc: Any, segments: list[Segment], rate_hz: float = 20.0, clock: Callable[[], float] = time.monotonic,
         sleep: Callable[[float], None] = time.sleep, stop_switch: str = "left_upper_switch") -> None:
    """Publish the script's commands at ``rate_hz`` in real time, then one centred 'stand' message."""
    t0 = clock()
    while (seg := segment_at(segments, clock() - t0)) is not None:
        lc.publish(RC_COMMAND, seg.message(stop_switch).encode())
        sleep(1.0 / rate_hz)
    lc.publish(RC_COMMAND, Segment(1.0, "stand").message(stop_switch).encode())


def keyboard(lc: Any, rate_hz: float = 20.0, stop_switch: str = "left_upper_switch") -> None:  # pragma: no cover - a tty
    """Keys to commands until q (module docstring); needs a terminal."""
    import select
    import termios
    import tty

    keys = {"w": "forward", "s": "backward", "a": "left", "d": "right", " ": "stand", "x": "stop"}
    fd = sys.stdin.fileno()
    old = termios.tcgetattr(fd)
    seg = Segment(1.0, "stand")
    try:
        tty.setcbreak(fd)
        while True:
            if select.select([sys.stdin], [], [], 1.0 / rate_hz)[0]:
                ch = sys.stdin.read(1)
                if ch == "q":
                    break
                if ch in keys:
                    seg = Segment(1.0, keys[ch])
                    print(f"\r{seg.action:<10}", end="", flush=True)
            lc.publish(RC_COMMAND, seg.message(stop_switch).encode())
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, old)
        lc.publish(RC_COMMAND, Segment(1.0, "stand").message(stop_switch).encode())
