"""Gymnasium ids for the environment's variants, so that ``gymnasium.make`` builds them.

==============================  ==========================================================
``tiangou/Imitation-v0``         one clip (the first of ``clips``/``clip_paths``)
``tiangou/ImitationMulti-v0``    several clips, one drawn per episode
``tiangou/ImitationPayload-v0``  one clip with extra base mass (``payload_kg``, else the config's, else 20)
==============================  ==========================================================

Each takes ``clips`` (MotionClips) or ``clip_paths`` (parquet files); without either it uses the
synthetic Tiangou trot of :mod:`tiangou.sim.reference` (a test reference, not CAR data). ``cfg``
(an :class:`EnvConfig`) or ``preset``/``overrides`` choose the configuration (default:
``conf/env.yaml``), and ``seed`` seeds it::

    import gymnasium, tiangou.sim
    env = gymnasium.make("tiangou/ImitationMulti-v0", clip_paths=["trot.parquet", "pace.parquet"])
    # or, without the import: gymnasium.make("tiangou.sim:tiangou/ImitationPayload-v0", payload_kg=40)
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import gymnasium as gym

from tiangou.sim.config import EnvConfig

if TYPE_CHECKING:  # loaded when an env is made: reading the env section needs no pandas
    from tiangou.motion.clip import MotionClip

VARIANTS = {"tiangou/Imitation-v0": "single", "tiangou/ImitationMulti-v0": "multi",
            "tiangou/ImitationPayload-v0": "payload"}


def default_clips(spec, variant: str) -> list[MotionClip]:
    """Synthetic trots: one at 0.5 m/s, or (multi) also a slow turning one and a faster one."""
    from tiangou.sim.reference import synthetic_trot_clip

    clips = [synthetic_trot_clip(spec, 4.0, 50.0, speed=0.5)]
    if variant == "multi":
        clips += [synthetic_trot_clip(spec, 4.0, 50.0, speed=0.3, yaw_rate=0.3),
                  synthetic_trot_clip(spec, 3.0, 50.0, speed=0.7)]
    return clips


def make_env(variant: str = "single", clips: Sequence[MotionClip] | None = None,
             clip_paths: Sequence[str | Path] | None = None, cfg: EnvConfig | None = None,
             preset: str | None = None, overrides: Sequence[str] = (), payload_kg: float | None = None,
             seed: int | None = None):
    """Build a :class:`TiangouImitationEnv` for ``variant`` ("single", "multi", "payload")."""
    from tiangou.config import load_config
    from tiangou.robots.spec import load_robot
    from tiangou.sim.env import TiangouImitationEnv

    cfg = cfg or load_config(preset, list(overrides)).env
    if variant == "payload":
        kg = float(payload_kg) if payload_kg is not None else (cfg.payload_kg or 20.0)
        cfg = cfg.model_copy(update={"payload_kg": kg})
        EnvConfig.model_validate(cfg.model_dump())  # range check of payload_kg
    spec = load_robot(cfg.robot)
    if clips is None and clip_paths is not None:
        from tiangou.motion.clip import MotionClip

        clips = [MotionClip.load(p) for p in clip_paths]
    clips = list(clips) if clips is not None else default_clips(spec, variant)
    if variant in ("single", "payload"):
        clips = clips[:1]
    return TiangouImitationEnv(clips, cfg, spec, seed)


def register_envs() -> None:
    """Register every id of :data:`VARIANTS` (idempotent)."""
    for env_id, variant in VARIANTS.items():
        if env_id not in gym.registry:
            gym.register(env_id, entry_point="tiangou.sim.registration:make_env", kwargs={"variant": variant},
                         disable_env_checker=True)
