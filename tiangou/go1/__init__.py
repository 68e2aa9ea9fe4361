"""The simulated Go1: PyBullet, a gait programme, convex MPC stance forces and Raibert swing legs."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # also what tasks.caching's static import scan follows into the lazy names' modules
    from tiangou.go1.simulate import Fell, simulate_go1

#: name -> module: imported on first use, so reading a config section imports no simulator or solver
_LAZY = {"Fell": "tiangou.go1.simulate", "simulate_go1": "tiangou.go1.simulate"}

__all__ = ["Fell", "simulate_go1"]


def __getattr__(name: str) -> Any:
    from tiangou.lazy import lazy_attribute

    return lazy_attribute("tiangou.go1", _LAZY, globals(), name)
