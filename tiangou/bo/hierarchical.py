"""The paper's hierarchical mode (§IV-B): architecture first, then the PPO knobs, then a pool.

1. ``arch``: the network factors (activation × layer sizes, 21 configurations) with every PPO
   knob at its baseline (Table II), ``arch_trials`` trials.
2. ``ppo``: the best network so far (highest posterior mean) with all 3,072 PPO combinations,
   ``ppo_trials`` trials.
3. ``pool``: the ``pool_architectures`` best networks × the ``pool_ppo`` best PPO combinations
   (4 × 7 = 28 by default, ranked by posterior mean around the best point so far); the remaining
   trials sample this pool, repeats allowed (noisy re-evaluations, as in the paper's Fig. 8).

The GP and its draws stay over the whole grid throughout; a phase only restricts where the
argmax is taken. Each phase's candidate set is frozen when the phase starts and saved with the
study, so a resumed study continues in the same phase with the same candidates.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from tiangou.bo.config import HierarchicalConfig
from tiangou.bo.space import SearchSpace

if TYPE_CHECKING:
    from tiangou.bo.study import Study

PHASES = ("arch", "ppo", "pool")


class HierarchicalSchedule:
    """Phase boundaries by trial count, and each phase's candidate indices."""

    def __init__(self, space: SearchSpace, cfg: HierarchicalConfig):
        if not space.architecture:
            raise ValueError("hierarchical mode needs the search space's 'architecture' factors")
        self.space, self.cfg = space, cfg
        self.arch_axes = [i for i, f in enumerate(space.factors) if f.name in space.architecture]
        self.ppo_axes = [i for i, f in enumerate(space.factors) if f.name not in space.architecture]
        self.candidates: dict[str, np.ndarray] = {}
        self.exhausted: set[str] = set()

    def _levels_fixed(self, levels: np.ndarray, axes: list[int]) -> dict[str, int]:
        return {self.space.factors[a].name: int(levels[a]) for a in axes}

    def _make(self, phase: str, study: Study) -> np.ndarray:
        sp = self.space
        if phase == "arch":
            base = sp.baseline_levels()
            return sp.subgrid({sp.factors[a].name: base[sp.factors[a].name] for a in self.ppo_axes})
        mean = study.gp.mean()
        explored = np.concatenate([self.candidates[p] for p in PHASES if p in self.candidates])
        best = sp.levels(int(explored[np.argmax(mean[explored])]))
        if phase == "ppo":
            return sp.subgrid(self._levels_fixed(best, self.arch_axes))
        # pool: rank networks with the best point's PPO knobs, PPO combos with its network
        archs = sp.subgrid(self._levels_fixed(best, self.ppo_axes))
        ppos = sp.subgrid(self._levels_fixed(best, self.arch_axes))
        top_a = archs[np.argsort(-mean[archs], kind="stable")[:self.cfg.pool_architectures]]
        top_p = ppos[np.argsort(-mean[ppos], kind="stable")[:self.cfg.pool_ppo]]
        la, lp = sp.levels(top_a), sp.levels(top_p)
        pool = []
        for a in la:
            for p in lp:
                lv = p.copy()
                lv[self.arch_axes] = a[self.arch_axes]
                pool.append(sp.index(lv))
        return np.asarray(pool, dtype=np.int64)

    def phase(self, study: Study, q: int) -> tuple[str, np.ndarray, bool, int]:
        """(phase name, candidates, repeats allowed, how many of ``q`` fit in this phase)."""
        started = len(study.trials)
        ends = (self.cfg.arch_trials, self.cfg.arch_trials + self.cfg.ppo_trials)
        # a phase whose candidates ran out (all tried or failed) hands its remaining trials on
        if started < ends[0] and "arch" not in self.exhausted:
            name, room = "arch", ends[0] - started
        elif started < ends[1] and "ppo" not in self.exhausted:
            name, room = "ppo", ends[1] - started
        else:
            name, room = "pool", q
        if name not in self.candidates:
            self.candidates[name] = self._make(name, study)
        return name, self.candidates[name], name == "pool", min(q, room)

    def region(self, study: Study) -> np.ndarray:
        """Candidates h* is chosen from: the pool once it exists, else every phase explored so far."""
        if "pool" in self.candidates:
            return self.candidates["pool"]
        if not self.candidates:
            return np.unique([t.index for t in study.trials]) if study.trials else np.arange(self.space.size)
        return np.unique(np.concatenate(list(self.candidates.values())))

    def state(self) -> dict[str, Any]:
        return {**{k: v.tolist() for k, v in self.candidates.items()}, "exhausted": sorted(self.exhausted)}

    def load_state(self, data: dict[str, Any]) -> None:
        self.exhausted = set(data.get("exhausted", []))
        self.candidates = {k: np.asarray(v, dtype=np.int64) for k, v in data.items() if k in PHASES}
