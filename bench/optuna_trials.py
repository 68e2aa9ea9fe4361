"""Optuna baselines on the synthetic objectives (run by bench/bench_bo.py with a throw-away venv's python).

Optuna is no dependency of the project: ``bench_bo.py`` makes a venv of its own at
``.tiangou/venv-bench-optuna`` that sees the project's packages through a ``.pth`` file, installs
optuna there and runs this script with it. The study is set up the way a user would: the
categorical factors and ``hidden`` as ``suggest_categorical`` over strings of their values, every
ordinal/log/log2 factor as ``suggest_int`` over its level index ordered by the encoded value (so
Optuna sees ordered integers); the value returned is the noisy evaluation (the bench's noise
model and seeding: ``noise_sd · N(0, 1)`` from ``np.random.default_rng([seed, 99])``), NaN for
the diverging corner, which Optuna records as a failed trial.

Prints one JSON object per seed, a list in all: ``regret`` (simple regret after each trial:
true optimum − best true value among the trials so far), ``s_per_suggestion`` (mean wall seconds
the optimiser took per trial: the previous ``tell`` plus this ``ask`` and its ``suggest_*`` calls,
the objective excluded), ``distinct`` (distinct configurations among the trials) and ``failed``.

    <venv>/bin/python bench/optuna_trials.py --objective branin --seed 0 --seed 1 --sampler gp
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tiangou.bo.space import SearchSpace  # noqa: E402
from tiangou.bo.synthetic import SyntheticObjective  # noqa: E402


def _label(value: Any) -> str:
    return "x".join(str(v) for v in value) if isinstance(value, list | tuple) else str(value)


def suggest_config(trial: Any, space: SearchSpace) -> dict[str, Any]:
    """One configuration of ``space`` from an Optuna ``trial`` (the set-up of the module docstring)."""
    levels = []
    for f, E in zip(space.factors, space.encodings, strict=True):
        if f.kind in ("categorical", "widths"):
            labels = [_label(v) for v in f.values]
            levels.append(labels.index(trial.suggest_categorical(f.name, labels)))
        else:
            order = np.argsort(E[:, 0], kind="stable")  # level indices by encoded value
            levels.append(int(order[trial.suggest_int(f.name, 0, f.size - 1)]))
    return space.config(int(space.index(np.asarray(levels))))


def run(objective: str, seed: int, sampler_name: str, trials: int, noise_sd: float) -> dict[str, Any]:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.ERROR)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    space = SearchSpace.from_yaml()
    obj = SyntheticObjective(space, objective, seed=seed, noise_sd=noise_sd, divergence=True)
    noise = np.random.default_rng([seed, 99])
    if sampler_name == "gp":
        sampler = optuna.samplers.GPSampler(seed=seed)
    elif sampler_name == "tpe":
        sampler = optuna.samplers.TPESampler(seed=seed)
    else:
        raise SystemExit(f"unknown sampler {sampler_name!r} (gp, tpe)")
    study = optuna.create_study(direction="maximize", sampler=sampler)
    best, regret, waits, seen, nans = -math.inf, [], [], set(), [0]
    clock = [time.perf_counter()]  # when the optimiser got control back (start, or the end of an objective call)

    def f(trial: optuna.Trial) -> float:
        nonlocal best
        cfg = suggest_config(trial, space)
        waits.append(time.perf_counter() - clock[0])
        i = space.index_of(cfg)
        seen.add(i)
        value = obj(cfg, noise)  # NaN where it diverges: Optuna marks the trial failed
        nans[0] += not math.isfinite(value)
        v = obj.true_value(i)
        best = max(best, v) if math.isfinite(v) else best
        regret.append(obj.best_value - best)
        clock[0] = time.perf_counter()
        return value

    study.optimize(f, n_trials=trials)
    states = [t.state.name for t in study.trials]
    return {"objective": objective, "seed": seed, "sampler": sampler_name, "trials": trials, "noise_sd": noise_sd,
            "optuna": optuna.__version__, "regret": regret, "s_per_suggestion": float(np.mean(waits)),
            "distinct": len(seen), "nan_returns": nans[0], "failed": states.count("FAIL")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objective", required=True)
    ap.add_argument("--seed", type=int, action="append", required=True, help="repeatable")
    ap.add_argument("--sampler", choices=("gp", "tpe"), required=True)
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--noise-sd", type=float, default=0.05)
    args = ap.parse_args()
    out = [run(args.objective, s, args.sampler, args.trials, args.noise_sd) for s in args.seed]
    json.dump(out, sys.stdout)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
