"""Build what a training or evaluation run needs from the config: reference clips and the vec env."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from tiangou.errors import DataError
from tiangou.motion.clip import MotionClip

if TYPE_CHECKING:
    from tiangou.sim.config import EnvConfig
    from tiangou.sim.vec_env import TiangouVecEnv


def reference_clips(paths: Sequence[str | Path], robot: str = "tiangou") -> list[MotionClip]:
    """Load the clips at ``paths``; none given: the synthetic trot of :mod:`tiangou.sim.reference`.

    The synthetic trot (4 s at 0.5 m/s) is for development and tests until retargeted clips exist.
    """
    if not paths:
        from tiangou.robots import load_robot
        from tiangou.sim.reference import synthetic_trot_clip

        return [synthetic_trot_clip(load_robot(robot))]
    clips = []
    for p in paths:
        if not Path(p).exists():
            raise DataError(f"{p}: reference clip not found")
        clips.append(MotionClip.load(p))
    return clips


def make_env(env_cfg: EnvConfig, clips: list[MotionClip], num_envs: int, seed: int, workers: int = 1,
             device: str = "cpu", history: int | None = None) -> TiangouVecEnv:
    """A :class:`tiangou.sim.TiangouVecEnv` of ``num_envs`` envs over ``clips`` (an rsl-rl VecEnv).

    history: the ``policy_history`` window (``PPOConfig.history``: H for the Transformer actor, else None).
    """
    from tiangou.sim.vec_env import TiangouVecEnv

    return TiangouVecEnv(clips, num_envs, env_cfg, device=device, workers=workers, seed=seed, history=history)
