"""The paper's hierarchical mode (§IV-B): architecture first, then the PPO knobs, then a pool.

1. ``arch``: the network factors (activation × layer sizes, 21 configurations) with every PPO
   knob at its baseline (Table II), ``arch_trials`` trials.
2. ``ppo``: the best network so far (highest posterior mean) with all 3,072 PPO combinations,
   ``ppo_trials`` trials.
3. ``pool``: the ``pool_architectures`` best networks × the ``pool_ppo`` best PPO combinations
   (4 × 7 = 28 by default, ranked by posterior mean around the best point so far); the remaining
   trials sample this pool, repeats allowed (noisy re-evaluations, as in the paper's Fig. 8).

Any search space works: its file marks the network factors (``architecture: [...]``; any names),
the rest are the PPO knobs. Phase 1 holds each knob at its ``baseline`` level; a knob the file gives
no baseline for is held at its middle level (``levels // 2``), and the study's summary names it
(:meth:`HierarchicalSchedule.defaulted`).

The GP and its draws stay over the whole grid throughout; a phase only restricts where the
argmax is taken. Each phase's candidate set is frozen when the phase starts and saved with the
study, so a resumed study continues in the same phase with the same candidates.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

from tiangou.bo.config import HierarchicalConfig
from tiangou.bo.gp import GridGP
from tiangou.bo.space import SearchSpace
from tiangou.errors import ConfigError


class _Tried(Protocol):
    @property
    def index(self) -> int: ...


class StudyView(Protocol):
    """What the schedule reads of a study (:class:`tiangou.bo.study.Study`, which holds the schedule): its GP
    and its trials, each with the grid index it tried."""

    @property
    def gp(self) -> GridGP: ...

    @property
    def trials(self) -> Sequence[_Tried]: ...

PHASES = ("arch", "ppo", "pool")


class HierarchicalSchedule:
    """Phase boundaries by trial count, and each phase's candidate indices."""

    def __init__(self, space: SearchSpace, cfg: HierarchicalConfig, source: str = "the search space"):
        names = [f.name for f in space.factors]
        if not space.architecture:
            raise ConfigError(f"{source}: bo.mode=hierarchical needs the network factors marked, e.g. "
                              f"`architecture: [{names[0]}]` (factors: {', '.join(names)})")
        if set(space.architecture) >= set(names):
            raise ConfigError(f"{source}: `architecture` lists every factor ({', '.join(names)}); the "
                              f"hierarchical mode needs at least one other factor to tune in its second phase")
        self.space, self.cfg = space, cfg
        self.arch_axes = [i for i, f in enumerate(space.factors) if f.name in space.architecture]
        self.ppo_axes = [i for i, f in enumerate(space.factors) if f.name not in space.architecture]
        self.candidates: dict[str, np.ndarray] = {}
        self.exhausted: set[str] = set()

    def defaulted(self) -> list[str]:
        """The PPO knobs phase 1 holds at their middle level, for want of a ``baseline`` (module docstring)."""
        return [self.space.factors[a].name for a in self.ppo_axes if self.space.factors[a].name not in self.space.baseline]

    def phase1_levels(self) -> dict[str, int]:
        """Phase 1's level of each PPO knob: its baseline, else its middle level."""
        base = self.space.baseline_levels()
        return {self.space.factors[a].name: base.get(self.space.factors[a].name, self.space.factors[a].size // 2)
                for a in self.ppo_axes}

    def _levels_fixed(self, levels: np.ndarray, axes: list[int]) -> dict[str, int]:
        return {self.space.factors[a].name: int(levels[a]) for a in axes}

    def _make(self, phase: str, study: StudyView) -> np.ndarray:
        sp = self.space
        if phase == "arch":
            return sp.subgrid(self.phase1_levels())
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

    def phase(self, study: StudyView, q: int) -> tuple[str, np.ndarray, bool, int]:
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

    def region(self, study: StudyView) -> np.ndarray:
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
