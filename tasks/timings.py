"""Where one command's wall time goes, for the benches: phases summed per name, written as JSON at exit.

Off unless ``TIANGOU_TIMINGS`` names a file (then :func:`enabled`); the CLI and the flows mark their
phases with :func:`phase` / :func:`add`, and :func:`tasks.tracking.client` times every MLflow client
call under ``tracking``. ``bench/bench_flow.py`` reads the file. Phases may nest (``tracking`` happens
inside ``stages`` too); the file also holds when the process started and when the command ended, on
the same clock (``time.time()``), so a bench can tell start-up and exit from the rest.
"""

from __future__ import annotations

import atexit
import json
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

ENV = "TIANGOU_TIMINGS"
PHASES: dict[str, float] = {}
MARKS: dict[str, float] = {}


def enabled() -> bool:
    return bool(os.environ.get(ENV))


def process_start() -> float:
    """When this process started [s since the epoch] (Linux ``/proc``; now elsewhere)."""
    try:
        with open("/proc/self/stat") as fh:
            ticks = int(fh.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/uptime") as fh:
            uptime = float(fh.read().split()[0])
        return time.time() - uptime + ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return time.time()


def add(name: str, seconds: float) -> None:
    if enabled():
        PHASES[name] = PHASES.get(name, 0.0) + float(seconds)


def mark(name: str) -> None:
    """Record the time of an event (the first time only), e.g. ``main`` when the CLI's entry point runs."""
    if enabled():
        MARKS.setdefault(name, time.time())


@contextmanager
def phase(name: str) -> Iterator[None]:
    start = time.perf_counter()
    try:
        yield
    finally:
        add(name, time.perf_counter() - start)


def timed_client(client: Any) -> Any:
    """``client`` whose method calls add to the ``tracking`` phase (itself when timings are off)."""
    return _Timed(client) if enabled() else client


class _Timed:
    def __init__(self, inner: Any):
        self._inner = inner

    def __getattr__(self, name: str) -> Any:
        attr = getattr(self._inner, name)
        if not callable(attr):
            return attr

        def call(*args: Any, **kwargs: Any) -> Any:
            with phase("tracking"):
                return attr(*args, **kwargs)

        return call


def _write() -> None:
    path = os.environ.get(ENV)
    if not path:
        return
    import sys

    data = {"phases": PHASES, "marks": {**MARKS, "process_start": process_start(), "exit": time.time()},
            "loaded": sorted({m.split(".")[0] for m in sys.modules} & {"torch", "rsl_rl", "prefect", "mlflow"})}
    tmp = f"{path}.{os.getpid()}.part"
    with open(tmp, "w") as fh:
        json.dump(data, fh, indent=1)
    os.replace(tmp, path)


if enabled():
    atexit.register(_write)
