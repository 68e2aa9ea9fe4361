"""A quick look at the environment: roll the reference-holding policy (zero offsets) and summarise.

With ``action_mode: offset`` a zero action tracks the reference pose under PD (plus the gravity
offset), which shows how far the robot gets without a learned policy, what each Eq. 13 term
gives, and which termination ends the episodes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tiangou.sim.env import TiangouImitationEnv
from tiangou.sim.reward import TERM_NAMES
from tiangou.sim.termination import REASONS


@dataclass
class RolloutSummary:
    """Mean reward and terms per step, episode lengths [steps] and how episodes ended."""

    steps: int
    mean_reward: float
    mean_terms: dict[str, float]
    episode_lengths: list[int]
    endings: dict[str, int] = field(default_factory=dict)


def zero_action_rollout(env: TiangouImitationEnv, steps: int, seed: int | None = 0) -> RolloutSummary:
    """Step ``env`` ``steps`` times with zero actions, resetting when an episode ends."""
    env.reset(seed=seed)
    assert env.action_space.shape is not None  # a Box always has one
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    rewards, terms, lengths, length = [], [], [], 0
    endings = dict.fromkeys([*REASONS, "truncated"], 0)
    for _ in range(steps):
        _, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        terms.append([info[f"reward_{n}"] for n in TERM_NAMES])
        length += 1
        if terminated or truncated:
            for n in REASONS:
                endings[n] += int(info[f"terminated_{n}"])
            endings["truncated"] += int(truncated)
            lengths.append(length)
            length = 0
            env.reset()
    mean_terms = dict(zip(TERM_NAMES, np.mean(terms, axis=0).tolist(), strict=True))
    return RolloutSummary(steps, float(np.mean(rewards)), mean_terms, lengths, endings)
