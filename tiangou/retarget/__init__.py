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
    from tiangou.lazy import lazy_attribute

    return lazy_attribute("tiangou.retarget", _LAZY, globals(), name)
