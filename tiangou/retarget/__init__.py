"""CAR retargeting (paper §III-B/C): markers, root pose, foot targets, the IK backbone, the five
consistency components, the pipeline of Algorithm 1, metrics (Eq. 4–6) and the ablation table.

``retarget(clip, source, target, cfg, variant)`` maps a source MotionClip onto a target robot.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from tiangou.retarget.config import GAITS, VARIANTS, Components, RetargetConfig

if TYPE_CHECKING:  # also what tasks.caching's static import scan follows into the lazy names' modules
    from tiangou.retarget.pipeline import STEPS, RetargetResult, retarget

#: name -> module: imported on first use, so reading a config section imports no simulator or solver
_LAZY = {"STEPS": "tiangou.retarget.pipeline", "RetargetResult": "tiangou.retarget.pipeline", "retarget": "tiangou.retarget.pipeline"}

__all__ = ["GAITS", "STEPS", "VARIANTS", "Components", "RetargetConfig", "RetargetResult", "retarget"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'tiangou.retarget' has no attribute {name!r}")
