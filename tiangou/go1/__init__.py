"""The simulated Go1: PyBullet, a gait programme, convex MPC stance forces and Raibert swing legs."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # also what tasks.caching's static import scan follows into the lazy names' modules
    from tiangou.go1.simulate import Fell, simulate_go1

#: name -> module: imported on first use, so reading a config section imports no simulator or solver
_LAZY = {"Fell": "tiangou.go1.simulate", "simulate_go1": "tiangou.go1.simulate"}

__all__ = ["Fell", "simulate_go1"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'tiangou.go1' has no attribute {name!r}")
