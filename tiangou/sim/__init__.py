"""The imitation environment for Tiangou: gymnasium Env, Eq. 13 reward, rsl-rl VecEnv, on PyBullet or MuJoCo.

- :class:`EnvConfig` — the ``env`` configuration section (``conf/env.yaml``)
- :class:`TiangouImitationEnv` — a ``gymnasium.Env`` (ids in :mod:`tiangou.sim.registration`)
- :class:`TiangouVecEnv` — an rsl-rl 5.x ``VecEnv``
- :func:`synthetic_trot_clip` — a synthetic Tiangou trot for tests (not CAR data)
- :mod:`tiangou.sim.backends` — ``env.backend``: pybullet (the reference), mujoco, mujoco_warp (GPU)

Importing the package registers the gymnasium ids; the classes load on first use, so reading the
``env`` config section does not import a simulator or torch.
"""

from __future__ import annotations

import importlib
from typing import Any

from tiangou.sim.config import EnvConfig
from tiangou.sim.registration import register_envs

register_envs()

_LAZY = {"TiangouImitationEnv": "tiangou.sim.env", "TiangouVecEnv": "tiangou.sim.vec_env",
         "synthetic_trot_clip": "tiangou.sim.reference", "ImitationBatch": "tiangou.sim.batch"}

__all__ = ["EnvConfig", "ImitationBatch", "TiangouImitationEnv", "TiangouVecEnv", "synthetic_trot_clip"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'tiangou.sim' has no attribute {name!r}")
