"""Pick a training run's checkpoint by walking it through the robot agent (beyond the paper).

The env's evaluation (nominal episodes from reference state initialisation) does not see what the agent does:
a start from the stand pose, the leash, the joystick's switches. On the command clips the agent's walks change a
lot from one checkpoint to the next (at 20-iteration spacing a checkpoint that tracks all four segments sits
beside one that stands still under "forward"), so the last checkpoint, or the best by training return, is a
poor pick. This module bundles every ``every``-th checkpoint, walks the paper's joystick sequence only (Go1,
mobility, robustness, switches and videos off) in ``evaluate.backend`` and in the ``cross_check`` simulators, and picks one
by ``rule``:

- ``champion``: survival over the sequence, then tracking error, in ``evaluate.backend`` (the rule that moves
  the ``champion`` alias: :func:`tiangou.evaluate.metrics.better`);
- ``tracked``: the number of segments tracked within ``evaluate.tolerance`` first, then as ``champion``;
- ``all_sims``: the worst simulator's survival, then the worst simulator's tracking error (a checkpoint that
  walks in one simulator only loses);
- ``load``: the loaded walk's survival and peak speed first (needs ``evaluate.mobility.enabled``);
- ``switches``: the worst simulator's survival, then the share of ``evaluate.switches`` walks that held (the
  switches are walked at ``switches`` points of the gait cycle per pair, in ``evaluate.backend``), then the worst
  simulator's tracking error: a checkpoint that tracks the sequence but crouches when the command changes at
  another point of its gait loses.

A checkpoint that fails to bundle or walk is a row with its error, never the pick.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from pydantic import Field, model_validator

from tiangou.config import Section
from tiangou.errors import ConfigError
from tiangou.evaluate.config import EVAL_BACKENDS, EvalBackend, EvaluateConfig

if TYPE_CHECKING:
    from tiangou.evaluate.suite import Evaluation, EvaluationSections
    from tiangou.learn.config import PPOConfig
    from tiangou.sim.config import EnvConfig

PickRule = Literal["champion", "tracked", "all_sims", "load", "switches"]
#: one walked checkpoint: its iteration, figures (floats), counts, or the error it failed with
Row = dict[str, float | int | str]
PICK_RULES: tuple[str, ...] = ("champion", "tracked", "all_sims", "load", "switches")
#: :func:`sequence_only` as ``--set`` overrides of the evaluate section (``tools/pick_checkpoint.py``)
#: the evaluate subsections :func:`sequence_only` turns off (with Go1 and the cross-check)
_OFF = ("mobility", "robustness", "switches", "video")
SEQUENCE_ONLY = ["evaluate.go1=false", "evaluate.cross_check=[]", *[f"evaluate.{k}.enabled=false" for k in _OFF]]


class PickConfig(Section):
    """Which checkpoints of the final training are walked through the agent, and which one is kept."""

    enabled: bool = Field(False, description=(
        "Walk the final training's checkpoints through the robot agent and register the best one instead of "
        "the last (beyond the paper, whose final policy is the last checkpoint)."))
    every: int = Field(100, ge=1, description=(
        "Walk every every-th iteration's checkpoint (model_<it>.pt with it % every == 0; the last always). "
        "Checkpoints exist every train.save_interval iterations, so use a multiple of it."))
    start: int = Field(0, ge=0, description="First iteration walked (the early ones do not walk).")
    rule: PickRule = Field("all_sims", description=(
        "champion: survival, then tracking error, in evaluate.backend; tracked: segments tracked first; "
        "all_sims: the worst simulator's survival, then its tracking error; load: the 40 kg walk first; switches: "
        "the worst simulator's survival, then the switches held (needs switches > 0), then the worst tracking error."))
    switches: int = Field(0, ge=0, description=(
        "Switch times per pair of evaluate.switches walked at each checkpoint besides the sequence (0: none). "
        "Each is a walk of about 7 s: 3 pairs x 2 add about 20 s per checkpoint."))
    cross_check: list[EvalBackend] = Field(
        default_factory=lambda: list[EvalBackend](["mujoco"]),
        description="Simulators the sequence is walked in besides evaluate.backend ([] for that one only).")

    @model_validator(mode="after")
    def _rule_needs(self) -> PickConfig:
        if self.rule == "all_sims" and not self.cross_check:
            raise ValueError("rule all_sims needs at least one cross_check simulator (or rule: champion)")
        if self.rule == "switches" and self.switches == 0:
            raise ValueError("rule switches needs switches > 0 (the switch times walked per pair)")
        return self


def checkpoints(run_dir: str | Path, every: int = 1, start: int = 0, only: list[int] | None = None
                ) -> list[tuple[int, Path]]:
    """``model_<it>.pt`` in ``run_dir``, by iteration: those in ``only``, else every ``every``-th from ``start``
    (the last one always)."""
    run_dir = Path(run_dir)
    found = sorted((int(m.group(1)), p) for p in run_dir.glob("model_*.pt")
                   if (m := re.fullmatch(r"model_(\d+)\.pt", p.name)))
    if not found:
        raise ConfigError(f"{run_dir}: no model_<iteration>.pt checkpoints")
    if only:
        have = dict(found)
        missing = [i for i in only if i not in have]
        if missing:
            raise ConfigError(f"{run_dir}: no checkpoint for iteration(s) {missing}; found {[i for i, _ in found]}")
        return [(i, have[i]) for i in only]
    picked = [(i, p) for i, p in found if i >= start and (every <= 1 or i % every == 0)]
    if found[-1] not in picked:
        picked.append(found[-1])
    return picked


def sequence_only(ecfg: EvaluateConfig, cross_check: Sequence[str] | None = None, switches: int = 0) -> EvaluateConfig:
    """``ecfg`` reduced to the joystick sequence walked through the agent: Go1, mobility, robustness, switches
    and videos off; the sequence walked again in ``cross_check`` (None: none). ``switches`` > 0: the switches'
    pairs walked too, at that many switch times each."""
    off = {k: getattr(ecfg, k).model_copy(update={"enabled": False}) for k in _OFF}
    if switches:
        off["switches"] = ecfg.switches.model_copy(update={"enabled": True, "count": switches})
    return ecfg.model_copy(deep=True, update={"go1": False, "cross_check": list(cross_check or []), **off})


def row_of(it: int, ev: Evaluation) -> Row:
    """One table row from an :class:`~tiangou.evaluate.suite.Evaluation` of the sequence."""
    import pandas as pd

    tab = ev.tables["tracking"]
    tab = tab[tab["robot"] == "tiangou"]
    row: Row = {"iteration": it, "survival": float(ev.key["survival"]),
                           "tracking_error": float(ev.key["tracking_error"]),
                           "tracked": int(tab["tracked"].astype(bool).sum()), "segments": len(tab)}
    for _, r in tab.iterrows():
        row[str(r["segment"])] = float(r["achieved"]) if pd.notna(r["achieved"]) else float("nan")
    s2s = ev.tables.get("sim_to_sim")
    if s2s is not None:  # the sequence walked in the cross-check simulators too
        for _, r in s2s[s2s["role"] != "evaluation"].iterrows():
            row[f"{r['simulator']}.survival"] = float(r["survival"])
            row[f"{r['simulator']}.tracking_error"] = float(r["tracking_error"])
    held = ev.key.get("switches_held")
    if held is not None:  # the switch walks (sequence_only's switches)
        row["switches_held"] = float(held)
    mob = ev.tables.get("mobility")
    if mob is not None:  # evaluate.mobility.enabled: the Fig. 16-17 walks (40 kg) too
        for _, r in mob.iterrows():
            row[f"{r['walk']}.survival"] = float(r["survival"])
            if "peak_mps" in r and pd.notna(r["peak_mps"]):
                row[f"{r['walk']}.peak_mps"] = float(r["peak_mps"])
    return row


def _num(row: Row, key: str, default: float = 0.0) -> float:
    """A figure of a row as a float (NaN, an error marker, reads as ``default``)."""
    v = row.get(key, default)
    return float(v) if isinstance(v, int | float) and v == v else default


def _worst(row: Row) -> tuple[float, float]:
    """(lowest survival, highest tracking error) over the simulators of a row (a missing error counts as inf)."""
    prefixes = ["", *[f"{b}." for b in EVAL_BACKENDS]]
    surv = [_num(row, p + "survival") for p in prefixes if p + "survival" in row]
    err = [_num(row, p + "tracking_error", math.inf) for p in prefixes if p + "tracking_error" in row]
    return min(surv), max(err)


def rank_key(rule: str) -> Callable[[Row], tuple[float, ...]]:
    """Sort key (higher is better) for a row under ``rule``."""
    if rule not in PICK_RULES:
        raise ConfigError(f"pick rule {rule!r}: expected one of {', '.join(PICK_RULES)}")

    def key(r: Row) -> tuple[float, ...]:
        if "error" in r:
            return (-1.0, -1.0, -math.inf, -math.inf)
        surv, err = _num(r, "survival"), _num(r, "tracking_error", math.inf)
        if rule == "tracked":
            return (_num(r, "tracked"), surv, -err, 0.0)
        if rule == "load":
            return (_num(r, "load.survival"), surv, _num(r, "load.peak_mps"), -err)
        if rule == "all_sims":
            worst_surv, worst_err = _worst(r)
            return (worst_surv, -worst_err, surv, -err)
        if rule == "switches":
            worst_surv, worst_err = _worst(r)
            return (worst_surv, _num(r, "switches_held"), -worst_err, -err)
        return (surv, -err, 0.0, 0.0)
    return key


@dataclass
class PickOutcome:
    rows: list[Row]
    best: Row
    rule: str
    checkpoint: Path
    bundle: Path
    seconds: float

    @property
    def iteration(self) -> int:
        return int(self.best["iteration"])


def pick_checkpoint(candidates: list[tuple[int, Path]], walk: Callable[[int, Path, Path], tuple[Path, Evaluation]],
                    work_dir: str | Path, rule: str = "champion",
                    on_row: Callable[[Row], None] | None = None) -> PickOutcome:
    """Walk each ``(iteration, checkpoint)`` and return the table and the best by ``rule``.

    ``walk(iteration, checkpoint, out_dir) -> (bundle path, Evaluation)`` bundles and walks one checkpoint
    (:func:`walk_checkpoint`); an exception there is the row's ``error``. ``on_row`` sees each row as it is made.
    Raises :class:`ConfigError` when no checkpoint could be walked."""
    key = rank_key(rule)
    if not candidates:
        raise ConfigError("no checkpoints to walk")
    work_dir = Path(work_dir)
    rows: list[Row] = []
    bundles: dict[int, Path] = {}
    paths = dict(candidates)
    start = time.perf_counter()
    for it, path in candidates:
        t0 = time.perf_counter()
        try:
            bundle, ev = walk(it, path, work_dir / str(it))
            row = row_of(it, ev)
            bundles[it] = bundle
        except Exception as exc:  # a broken checkpoint is a row, not the end of the table
            row = {"iteration": it, "error": f"{type(exc).__name__}: {exc}"}
        row["wall_s"] = round(time.perf_counter() - t0, 1)
        rows.append(row)
        if on_row:
            on_row(row)
    ok = [r for r in rows if "error" not in r]
    if not ok:
        raise ConfigError("no checkpoint could be walked: " + "; ".join(f"{r['iteration']}: {r['error']}" for r in rows))
    best = max(ok, key=key)
    it = int(best["iteration"])
    return PickOutcome(rows=rows, best=best, rule=rule, checkpoint=paths[it], bundle=bundles[it],
                       seconds=time.perf_counter() - start)


def walk_checkpoint(checkpoint: str | Path, ppo: PPOConfig, env: EnvConfig, clip_paths: Sequence[str | Path],
                    sections: EvaluationSections, out_dir: str | Path) -> tuple[Path, Evaluation]:
    """Bundle ``checkpoint`` (as the register stage does) into ``out_dir`` and walk it under ``sections``
    (``evaluate``, ``deploy``, ``gaits``; :func:`sequence_only` for the sequence alone)."""
    from tiangou.deploy.bundle import bundle_checkpoint
    from tiangou.evaluate.suite import evaluate_bundle

    _, bundle = bundle_checkpoint(checkpoint, ppo, env, clip_paths, out_dir)
    zp = Path(bundle["path"])
    return zp, evaluate_bundle(zp.read_bytes(), sections)


def describe(best: Row) -> str:
    """One line on a picked row."""
    text = (f"iteration {best['iteration']}: survival {best['survival']:.3f}, tracking error "
            f"{best['tracking_error']:.3f}, {best['tracked']}/{best['segments']} segments tracked")
    for k, v in best.items():
        if k.endswith(".tracking_error"):
            sim = k.split(".")[0]
            text += f"; {sim} survival {best.get(sim + '.survival', float('nan')):.3f}, tracking error {v:.3f}"
    if "switches_held" in best:
        text += f"; switches held {best['switches_held']:.2f}"
    return text
