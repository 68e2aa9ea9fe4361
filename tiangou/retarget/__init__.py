"""CAR retargeting (paper §III-B/C): markers, root pose, foot targets, the IK backbone, the five
consistency components, the pipeline of Algorithm 1, metrics (Eq. 4–6) and the ablation table.

``retarget(clip, source, target, cfg, variant)`` maps a source MotionClip onto a target robot.
"""

from tiangou.retarget.config import GAITS, VARIANTS, Components, RetargetConfig
from tiangou.retarget.pipeline import STEPS, RetargetResult, retarget

__all__ = ["GAITS", "STEPS", "VARIANTS", "Components", "RetargetConfig", "RetargetResult", "retarget"]
