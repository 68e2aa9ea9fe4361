"""Per-episode physical parameters: friction, base mass (payload, mass randomisation), latency."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tiangou.sim.config import EnvConfig


@dataclass(frozen=True)
class EpisodePhysics:
    """friction (lateral, ground and feet), base_mass [kg], latency [physics steps]."""

    friction: float
    base_mass: float
    latency_steps: int


def sample_physics(cfg: EnvConfig, base_mass0: float, rng: np.random.Generator) -> EpisodePhysics:
    """Nominal physics, or a draw from ``cfg.randomization`` when it is enabled.

    The payload is added on top of the (possibly scaled) trunk mass: base = m₀ · scale + payload.
    """
    dr = cfg.randomization
    if not dr.enabled:
        return EpisodePhysics(cfg.friction, base_mass0 + cfg.payload_kg, 0)
    friction = float(rng.uniform(*dr.friction))
    scale = float(rng.uniform(*dr.mass_scale))
    latency = float(rng.uniform(*dr.latency))
    return EpisodePhysics(friction, base_mass0 * scale + cfg.payload_kg, int(round(latency / cfg.sim_dt)))
