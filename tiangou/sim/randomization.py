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


def sample_physics(cfg: EnvConfig, base_mass0: float, rng: np.random.Generator,
                   payload_high: float | None = None, payload_fraction: float = 1.0) -> EpisodePhysics:
    """Nominal physics, or a draw from ``cfg.randomization`` when it is enabled.

    The payload is added on top of the (possibly scaled) trunk mass: base = m₀ · scale + payload, the
    payload being ``env.payload_kg`` plus a draw from ``randomization.payload_kg`` (its top capped at
    ``payload_high`` when given). A zero-width payload range draws nothing, so the other draws stay
    as they were before payloads were randomised. ``payload_fraction`` (the curriculum's,
    :meth:`RandomizationConfig.payload_fraction`) opens that much of the (capped) range above its low
    end: at 0 the range has no width, and an episode draws as if it had none.
    """
    dr = cfg.randomization
    if not dr.enabled:
        return EpisodePhysics(cfg.friction, base_mass0 + cfg.payload_kg, 0)
    friction = float(rng.uniform(*dr.friction))
    scale = float(rng.uniform(*dr.mass_scale))
    latency = float(rng.uniform(*dr.latency))
    lo, hi = dr.payload_kg
    hi = hi if payload_high is None else max(lo, min(hi, payload_high))
    hi = lo + payload_fraction * (hi - lo) if payload_fraction < 1.0 else hi
    payload = cfg.payload_kg + (float(rng.uniform(lo, hi)) if hi > lo else lo)
    return EpisodePhysics(friction, base_mass0 * scale + payload, int(round(latency / cfg.sim_dt)))
