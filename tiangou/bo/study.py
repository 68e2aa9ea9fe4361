"""A BO study: trials, the GP posterior, suggestions, persistence and resumption.

A trial is suggested (``pending``), then either observed (``complete``, its value conditions the
GP) or failed (``failed``: the objective's verdict, a NaN return or a diverged training; the
configuration is never suggested again, so a broken configuration is not retried forever). A
trial whose objective crashed (a bug, not a verdict on the configuration) stays ``pending`` with
the crash in its ``error`` (:meth:`Study.crashed`), so a resume after the fix runs it again. The
state is written to ``path`` (atomic JSON, fsync'ed) after every change, so a study killed at any
point loads back with every completed trial; the trials that were running come back ``pending``
(:meth:`Study.pending`) to be run again.

One writer at a time
--------------------
A study file has one writer at a time, enforced with an exclusive ``flock`` on ``<path>.lock``
(Linux/POSIX): :meth:`Study.locked` holds it for a whole session (the ``bo`` flow holds it for its
run, so a second ``tiangou bo`` on the same study is refused with :class:`~tiangou.errors.InUseError`
naming the holder, or waits up to ``timeout`` s and then loads what the first one left). A study
used without :meth:`Study.locked` takes the lock for each save only, and refuses the save
(``InUseError``) if the file changed since this object read or wrote it: every save stamps a new
random ``revision`` into the file, so a load-modify-save of two processes cannot silently drop
the other's observations. The writers are not merged: trial ids are positions in the trial list
and each writer's pending trials are its own suggestions, so a merge would give two different
trials the same id or suggest one configuration twice. Concurrent writers take turns instead
(``Study.locked(path, timeout=...)`` around each load-modify-save).

The lock file is left in place after use (removing it would race with a process about to lock
it); a lock is released when its holder exits, however it exits, so a killed run leaves none.
"""

from __future__ import annotations

import json
import math
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np

from tiangou.bo import answer
from tiangou.bo.acquisition import initial_batch, logei_batch, replay_radius, thompson_trust_region
from tiangou.bo.config import GPConfig, HierarchicalConfig
from tiangou.bo.fit import bounds_for, fit_hyperparameters
from tiangou.bo.gp import GridGP
from tiangou.bo.hierarchical import HierarchicalSchedule
from tiangou.bo.kernel import KernelParams
from tiangou.bo.space import SearchSpace
from tiangou.bo.study_lock import SAVE_LOCK_TIMEOUT_S, StudyLock, disk_revision, lock_path  # noqa: F401
from tiangou.bo.thompson import thompson_batch
from tiangou.errors import ConfigError, DataError, InUseError
from tiangou.paths import atomic_write

#: the version of the state file :meth:`Study.save` writes
STATE_VERSION = 2
#: what version-1 files (written before these settings existed) meant: read with these, not today's defaults
V1_GP = {"kernel": "rbf", "hyperprior": "none", "refit_growth": 0.0, "fit_restarts": 2, "acquisition": "thompson",
         "noise_floor": 1e-4, "fit_restarts_below": 10**9, "fit_max_obs": 10**9, "init_design": "thompson"}


@dataclass
class Trial:
    """One evaluation: grid ``index``, its ``config`` dict, ``status``, ``value`` (average return)."""

    id: int
    index: int
    config: dict[str, Any]
    status: str = "pending"  # pending | complete | failed (a pending trial with an error crashed the study)
    value: float | None = None
    phase: str = "full"
    error: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


def _length_scales(space: SearchSpace, gp: GPConfig) -> np.ndarray:
    if isinstance(gp.length_scale, dict):
        unknown = set(gp.length_scale) - {f.name for f in space.factors}
        if unknown:
            raise ConfigError(f"bo.gp.length_scale: unknown factors {sorted(unknown)}")
        return np.array([gp.length_scale.get(f.name, 0.5) for f in space.factors], dtype=float)
    return np.full(len(space.factors), float(gp.length_scale))


class Study:
    """Thompson-sampling BO over ``space`` (all of it in ``mode="full"``, phased in ``"hierarchical"``).

    ``path``: the state file, rewritten after every change (module docstring: one writer at a time).
    """

    def __init__(self, space: SearchSpace, gp: GPConfig | None = None, mode: str = "full",
                 hierarchical: HierarchicalConfig | None = None, seed: int = 0, path: str | Path | None = None):
        if mode not in ("full", "hierarchical"):
            raise ConfigError(f"bo.mode must be 'full' or 'hierarchical', got {mode!r}")
        self.space, self.mode, self.seed = space, mode, int(seed)
        self.gp_config = gp or GPConfig()
        self.hier_config = hierarchical or HierarchicalConfig()
        self.path = Path(path) if path else None
        c = self.gp_config
        signal = c.signal_var if c.prior == "paper" else 1.0
        self.gp = GridGP(space, KernelParams(signal, _length_scales(space, c)), c.noise_var, c.prior, c.prior_mean,
                         c.kernel)
        self._last_fit_n = 0  # observations at the last refit
        self.trials: list[Trial] = []
        self.schedule = HierarchicalSchedule(space, self.hier_config) if mode == "hierarchical" else None
        self._lock: StudyLock | None = None  # the session lock of Study.locked, while it holds one
        # the revision this object last read from or wrote to ``path``; None until it has done either
        # (a new study overwrites what is there, as a fresh study should)
        self._revision: str | None = None
        self._bound = False

    # ---- queries --------------------------------------------------------------------------------
    def completed(self) -> list[Trial]:
        return [t for t in self.trials if t.status == "complete"]

    def pending(self) -> list[Trial]:
        return [t for t in self.trials if t.status == "pending"]

    def failed(self) -> list[Trial]:
        return [t for t in self.trials if t.status == "failed"]

    def _find_pending(self, index: int) -> Trial | None:
        return next((t for t in self.trials if t.status == "pending" and t.index == index), None)

    # ---- suggestions ----------------------------------------------------------------------------
    def _allowed(self, candidates: np.ndarray | None, repeats: bool) -> np.ndarray:
        allowed = np.zeros(self.space.size, dtype=bool)
        if candidates is None:
            allowed[:] = True
        else:
            allowed[candidates] = True
        for t in self.trials:
            if t.status == "pending" or t.status == "failed" or (t.status == "complete" and not repeats):
                allowed[t.index] = False
        return allowed

    def suggest_trials(self, q: int = 1) -> list[Trial]:
        """Up to ``q`` new pending trials (distinct, none of them pending already); saved at once."""
        out: list[Trial] = []
        while len(out) < q:
            if self.schedule is None:
                phase, candidates, repeats, room = "full", None, False, q - len(out)
            else:
                phase, candidates, repeats, room = self.schedule.phase(self, q - len(out))
            rng = np.random.default_rng([self.seed, len(self.trials), 1])
            picks = self._acquire(room, rng, self._allowed(candidates, repeats))
            for i in picks:
                trial = Trial(len(self.trials), int(i), self.space.config(int(i)), phase=phase)
                self.trials.append(trial)
                out.append(trial)
            if len(picks) < room:  # the candidates are exhausted
                if self.schedule is None or phase == "pool":
                    break
                self.schedule.exhausted.add(phase)
        self.save()
        return out

    def _acquire(self, q: int, rng: np.random.Generator, allowed: np.ndarray) -> list[int]:
        """Up to ``q`` picks among ``allowed`` by ``bo.gp.acquisition`` (:mod:`tiangou.bo.acquisition`)."""
        c = self.gp_config
        started = len(self.trials)
        if started < c.init_trials:
            room = min(q, c.init_trials - started)
            picks = initial_batch(self.gp, c.init_design, started, room, c.init_trials, self.seed, rng, allowed)
            if room < q:  # the rest of the batch: the acquisition, with the design's picks taken
                rest = allowed.copy()
                rest[picks] = False
                picks += self._model_picks(q - room, rng, rest)
            return picks
        return self._model_picks(q, rng, allowed)

    def _model_picks(self, q: int, rng: np.random.Generator, allowed: np.ndarray) -> list[int]:
        c = self.gp_config
        if c.acquisition == "thompson" or self.gp.n == 0:
            return thompson_batch(self.gp, q, rng, allowed)
        if c.acquisition == "thompson_tr":
            return thompson_trust_region(self.gp, q, rng, allowed, cast(int, self.trust_radius()))  # thompson_tr: set
        return logei_batch(self.gp, q, rng, allowed, top=c.ei_candidates, n_random=c.ei_random)

    def trust_radius(self) -> int | None:
        """The trust region's radius now (``thompson_tr``), None for the other acquisitions."""
        c = self.gp_config
        if c.acquisition != "thompson_tr":
            return None
        values = [cast(float, t.value) for t in self.completed()]  # a complete trial has a value
        return replay_radius(values, c.init_trials, c.tr_radius, len(self.space.shape),
                             c.tr_success, c.tr_failure).radius

    def suggest(self, q: int = 1) -> list[dict[str, Any]]:
        """Configs of up to ``q`` new trials (Thompson draws over every allowed candidate)."""
        return [t.config for t in self.suggest_trials(q)]

    # ---- results --------------------------------------------------------------------------------
    def observe(self, config: dict[str, Any], value: float, **extra: Any) -> Trial:
        """Record ``value`` for ``config`` (its pending trial, or a new one); NaN/inf -> :meth:`fail`."""
        index = self.space.index_of(config)
        if value is None or not math.isfinite(float(value)):
            return self.fail(config, f"non-finite value {value!r}")
        trial = self._find_pending(index) or self._new_trial(index)
        trial.status, trial.value, trial.extra = "complete", float(value), dict(extra)
        trial.error = ""  # a crash of an earlier attempt (Study.crashed) is history: its MLflow run keeps it
        self.gp.add(index, float(value))
        self._maybe_refit()
        self.save()
        return trial

    def fail(self, config: dict[str, Any], error: str = "failed") -> Trial:
        """Record ``config``'s trial as failed; the configuration is excluded from later suggestions."""
        index = self.space.index_of(config)
        trial = self._find_pending(index) or self._new_trial(index)
        trial.status, trial.error = "failed", str(error)[:2000]
        self.save()
        return trial

    def crashed(self, trial_id: int, error: str) -> Trial:
        """Record that trial ``trial_id``'s objective crashed (a bug, not a verdict on its configuration).

        The trial stays ``pending`` (a resume runs it again, first) with the crash in its ``error``.
        """
        trial = self.trials[int(trial_id)]
        if trial.status == "pending":
            trial.error = f"crashed (rerun on resume): {error}"[:8000]
            self.save()
        return trial

    def _new_trial(self, index: int) -> Trial:
        t = Trial(len(self.trials), index, self.space.config(index), phase="external")
        self.trials.append(t)
        return t

    def _maybe_refit(self) -> None:
        """Refit the hyperparameters when due: every ``refit_every`` observations, and (``refit_growth``)
        not before the data grew by that fraction since the last refit."""
        c, n = self.gp_config, self.gp.n
        if not c.fit or n < c.min_fit_obs or n % c.refit_every:
            return
        if self._last_fit_n and n - self._last_fit_n < c.refit_growth * self._last_fit_n:
            return
        self.refit()

    def refit(self) -> None:
        """Fit the hyperparameters now, as the study's schedule does (warm start; random restarts only below
        ``fit_restarts_below`` observations; at most ``fit_max_obs`` of them)."""
        c, n = self.gp_config, self.gp.n
        restarts = c.fit_restarts if n < c.fit_restarts_below else 0
        params, noise = fit_hyperparameters(self.gp, bounds_for(c.hyperprior, c.noise_floor), restarts=restarts,
                                            rng=np.random.default_rng([self.seed, n]), hyperprior=c.hyperprior,
                                            max_obs=c.fit_max_obs)
        self.gp.set_hyperparameters(params, noise)
        self._last_fit_n = n

    # ---- the answer -----------------------------------------------------------------------------
    def region(self) -> np.ndarray | None:
        """Where h* is looked for: the whole grid (full) or the explored phases (hierarchical)."""
        return None if self.schedule is None else self.schedule.region(self)

    def best_index(self, among: str = "grid") -> int:
        """Grid index of h* (:func:`tiangou.bo.answer.best_index`; ``among``: grid or trials)."""
        return answer.best_index(self, among)

    def best(self, among: str = "grid") -> dict[str, Any]:
        """h*: the configuration with the highest posterior mean (Algorithm 2, step 8; ``among``: :meth:`best_index`)."""
        return self.space.config(self.best_index(among))

    def posterior_table(self, top: int = 28) -> list[dict[str, Any]]:
        """The ``top`` configurations by posterior mean (:func:`tiangou.bo.answer.posterior_table`)."""
        return answer.posterior_table(self, top)

    # ---- persistence ----------------------------------------------------------------------------
    def state(self) -> dict[str, Any]:
        p = self.gp.kernel.params
        return {"version": STATE_VERSION, "space": self.space.to_dict(), "mode": self.mode, "seed": self.seed,
                "gp": self.gp_config.model_dump(mode="json"), "hierarchical": self.hier_config.model_dump(mode="json"),
                "hyper": {"signal_var": p.signal_var, "length_scales": p.length_scales.tolist(),
                          "noise_var": self.gp.noise_var, "last_fit_n": self._last_fit_n},
                "phases": self.schedule.state() if self.schedule else {},
                "trials": [asdict(t) for t in self.trials]}

    def save(self, path: str | Path | None = None) -> None:
        """Write the state atomically (:func:`~tiangou.paths.atomic_write`: temp file, fsync, rename).

        To its own ``path``: under the writer lock (held by :meth:`locked`, else taken for this save),
        refused with :class:`InUseError` when another process holds the study or changed the file
        since this object read or wrote it. ``path`` elsewhere: a plain copy (an artifact), no lock.
        """
        own = self.path is not None and (path is None or Path(path) == self.path)
        target = self.path if own else (Path(path) if path else None)
        if target is None:
            return
        if not own:
            self._write(target, self.state())
            return
        if self._lock is not None:  # this object holds the study: nobody else can have written it
            self._write_own()
            return
        with StudyLock(target, "save").acquire(SAVE_LOCK_TIMEOUT_S):
            if self._bound and disk_revision(target) != self._revision:
                raise InUseError(
                    f"{target}: the study file was changed by another process since this one read it; saving "
                    f"would drop that process's trials. Load it again (Study.load), or open it with Study.locked "
                    f"so that writers take turns")
            self._write_own()

    def _write_own(self) -> None:
        assert self.path is not None
        self._revision = uuid.uuid4().hex
        self._write(self.path, self.state())
        self._bound = True

    def _write(self, target: Path, state: dict[str, Any]) -> None:
        with atomic_write(target) as tmp:
            tmp.write_text(json.dumps({**state, "revision": self._revision}, indent=1, default=float))

    @classmethod
    def load(cls, path: str | Path) -> Study:
        """A study from its state file: completed trials re-condition the GP, pending ones stay pending."""
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise DataError(f"{path}: not a readable study state ({exc})") from None
        version = data.get("version", 1) if isinstance(data, dict) else None
        if version not in (1, STATE_VERSION):
            raise DataError(f"{path}: study state version {version!r}; this tiangou reads versions 1 and "
                            f"{STATE_VERSION} (a newer tiangou wrote it: upgrade, or start a new study)")
        gp = dict(data["gp"])
        if version == 1:  # the settings that did not exist yet keep the meaning they had
            gp = {**V1_GP, **gp}
        try:
            gp_config = GPConfig(**gp)
        except ValueError as exc:
            raise DataError(f"{path}: study state (version {version}): bad gp settings: {exc}") from None
        study = cls(SearchSpace.from_dict(data["space"], str(path)), gp_config, data["mode"],
                    HierarchicalConfig(**data["hierarchical"]), data["seed"], path)
        h = data["hyper"]
        study.gp.set_hyperparameters(KernelParams(h["signal_var"], np.asarray(h["length_scales"])), h["noise_var"])
        study._last_fit_n = int(h.get("last_fit_n", 0))
        study.trials = [Trial(**t) for t in data["trials"]]
        for t in study.trials:
            if t.status == "complete":
                study.gp.add(t.index, cast(float, t.value))  # a complete trial has a value
        if study.schedule is not None:
            study.schedule.load_state(data.get("phases", {}))
        study._revision, study._bound = data.get("revision"), True
        return study

    @classmethod
    @contextmanager
    def locked(cls, path: str | Path, new: Callable[[], Study] | None = None, resume: bool = True,
               timeout: float = 0.0) -> Iterator[Study]:
        """The study at ``path``, open for writing by this process alone for the ``with`` block.

        Takes the writer lock (waiting up to ``timeout`` s, then :class:`InUseError` naming the
        holder), then loads the file, or calls ``new()`` for a study when there is no file or
        ``resume`` is false (a fresh study replaces the old one at its first save). Saves in the
        block skip the revision check: the lock keeps every other writer out. Released on exit,
        however the block exits.
        """
        path = Path(path)
        lock = StudyLock(path, "session").acquire(timeout)
        try:
            if resume and path.exists():
                study = cls.load(path)
            elif new is None:
                raise DataError(f"{path}: no study state to resume, and no new study given")
            else:
                study = new()
                study.path = path
            study._lock = lock
            try:
                yield study
            finally:
                study._lock = None
        finally:
            lock.release()
