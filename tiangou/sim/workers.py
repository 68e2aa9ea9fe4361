"""Subprocess workers, each running an :class:`ImitationBatch` of a slice of the environments.

A machine with more cores steps its worlds in parallel: the main process sends every worker its
slice of the actions at once, then collects the results (one round trip per control step). Workers
are forked by default (``spawn`` would re-import the caller's main module, which breaks scripts
without an ``if __name__ == "__main__"`` guard); they use only numpy and PyBullet, never torch. Each worker gets its own seed, derived from the vectorised env's seed and its index.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from multiprocessing.connection import Connection
from multiprocessing.context import SpawnContext
from multiprocessing.process import BaseProcess
from pathlib import Path
from typing import Any, cast

import numpy as np

from tiangou.motion.clip import MotionClip


def _serve(conn: Connection, clips: list[MotionClip], n: int, cfg_data: dict, robot: str, seeds: list[int]) -> None:
    from tiangou.robots.spec import load_robot
    from tiangou.sim.batch import ImitationBatch
    from tiangou.sim.config import EnvConfig

    try:
        batch = ImitationBatch(clips, n, EnvConfig.model_validate(cfg_data), load_robot(robot), seeds)
        conn.send(("ok", None))
    except Exception as exc:  # the parent re-raises it with the worker's message
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
        return
    while True:
        cmd, data = conn.recv()
        try:
            if cmd == "step":
                conn.send(("ok", batch.step_autoreset(*data)))
            elif cmd == "obs":
                conn.send(("ok", batch.obs.copy()))
            elif cmd == "payload":
                batch.payload_fraction = float(data)
                conn.send(("ok", batch.payload_fraction))
            elif cmd == "cpu":
                conn.send(("ok", time.process_time()))
            elif cmd == "reset":
                batch.reset()
                conn.send(("ok", batch.obs.copy()))
            elif cmd == "close":
                batch.close()
                conn.send(("ok", None))
                return
        except Exception as exc:
            conn.send(("error", f"{type(exc).__name__}: {exc}"))


class WorkerPool:
    """``len(sizes)`` worker processes; worker w simulates ``sizes[w]`` environments seeded ``seeds[w]``."""

    def __init__(self, clips: list[MotionClip], sizes: list[int], cfg_data: dict, robot: str | Path, seeds: list[list[int]],
                 start_method: str = "fork"):
        ctx = cast(SpawnContext, mp.get_context(start_method))  # every start method's context has Process
        self.sizes = sizes
        self.conns: list[Connection] = []
        self.procs: list[BaseProcess] = []
        for n, seed in zip(sizes, seeds, strict=True):
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_serve, args=(child, clips, n, cfg_data, str(robot), seed), daemon=True)
            proc.start()
            child.close()
            self.conns.append(parent)
            self.procs.append(proc)
        for conn in self.conns:
            self._receive(conn)

    @staticmethod
    def _receive(conn: Connection) -> Any:
        try:
            status, payload = conn.recv()
        except EOFError:
            raise RuntimeError("environment worker exited unexpectedly (see its output above)") from None
        if status != "ok":
            raise RuntimeError(f"environment worker failed: {payload}")
        return payload

    def _broadcast(self, cmd: str, data: Any = None) -> list[Any]:
        """Send every worker ``(cmd, data)``, then gather their answers in worker order."""
        for conn in self.conns:
            conn.send((cmd, data))
        return [self._receive(conn) for conn in self.conns]

    def bounds(self) -> list[tuple[int, int]]:
        edges = np.concatenate([[0], np.cumsum(self.sizes)])
        return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True)]

    def step(self, actions: np.ndarray, time_out: np.ndarray) -> list[dict[str, np.ndarray]]:
        """Send every worker its slice, then gather their :meth:`ImitationBatch.step_autoreset` results."""
        for conn, (a, b) in zip(self.conns, self.bounds(), strict=True):
            conn.send(("step", (actions[a:b], time_out[a:b])))
        return [self._receive(conn) for conn in self.conns]

    def observations(self) -> list[np.ndarray]:
        """Every worker's current observations (n_w, critic_dim)."""
        return self._broadcast("obs")

    def reset(self) -> list[np.ndarray]:
        return self._broadcast("reset")

    def set_payload_fraction(self, fraction: float) -> list[float]:
        """Set every worker's :attr:`ImitationBatch.payload_fraction`; what each now holds."""
        return [float(f) for f in self._broadcast("payload", float(fraction))]

    def cpu_seconds(self) -> float:
        """CPU time [s] the worker processes have used so far, summed."""
        return float(sum(self._broadcast("cpu")))

    def close(self) -> None:
        for conn in self.conns:
            try:
                conn.send(("close", None))
                conn.recv()
            except (OSError, EOFError):
                pass
        for proc in self.procs:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.terminate()
        self.conns, self.procs = [], []
