"""Benchmarks of the Bayesian optimisation (prints figures; no asserts).

1. Mean time per suggestion over all 64,512 candidates, refits included, at n = 40, 200, 1000
   observations, for each study variant (goals: ≤ 20 ms at 200, ≤ 100 ms at 1000, with
   ``OMP_NUM_THREADS=1``): suggest + observe + one refit spread over the refit interval.
2. Simple regret after 10/20/40 trials on the synthetic objectives (tiangou.bo.synthetic:
   ppo_like, gp_sample, bumps, branin, hartmann6, levy) over the same grid, median and quartiles
   over the seeds, for: random search; the platform's study variants (:data:`VARIANTS`, label ->
   GPConfig overrides plus an optional "mode"; ``--variant LABEL:key=value,...`` adds or replaces
   one); Optuna's GPSampler and TPESampler (optuna-gp, optuna-tpe), run by bench/optuna_trials.py
   in a throw-away venv (.tiangou/venv-bench-optuna, made and filled on first use; optuna is no
   dependency of the project) and cached under .tiangou/bench/optuna/. Also the mean optimiser
   seconds per trial of each method; a summary line per objective (is ``default`` ≤ both Optuna
   samplers and below random at 40 trials, not worse at 10/20?); all of it as JSON (``--out``).
3. Trial throughput of the bo flow with 1 and 2 Dask workers (synthetic trials burning
   ``--work-s`` seconds of CPU each, so the figure is about the runner, not the objective).

    .venv/bin/python bench/bench_bo.py [--seeds 20] [--jobs 2] [--objectives branin,levy]
        [--only-variants default,hier] [--variant ls03:length_scale=0.3,fit=false] [--no-optuna]
        [--skip-latency] [--skip-regret] [--skip-throughput]
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml
from pydantic import ValidationError

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tiangou.bo import (  # noqa: E402
    GPConfig,
    HierarchicalConfig,
    SearchSpace,
    Study,
    SyntheticObjective,
)
from tiangou.bo.synthetic import NAMES  # noqa: E402

CHECKPOINTS = (10, 20, 40)


def refit_interval(gp: GPConfig, n: int) -> int:
    """Observations between two refits at ``n`` (``refit_every``, and ``refit_growth`` of the data)."""
    every = gp.refit_every
    return max(every, int(np.ceil(gp.refit_growth * n / every)) * every)


def _refit(study: Study, gp: GPConfig) -> float:
    """One refit of ``study`` as its schedule does it (:meth:`Study.refit`); its wall seconds."""
    t0 = time.perf_counter()
    if gp.fit:
        study.refit()
    return time.perf_counter() - t0


def bench_latency(space: SearchSpace, variants: dict[str, dict], sizes: tuple[int, ...] = (40, 200, 1000),
                  window: int = 10) -> None:
    """Mean time per suggestion including refits at n observations, for each study variant.

    A study of the variant is filled with n observations of ``ppo_like`` at random grid points and fitted
    (its state after n trials); then ``window`` cycles of suggest(1) + observe are timed with the refits
    off, and one refit at n (as the study does it: warm start, restarts only below fit_restarts_below,
    at most fit_max_obs points) is timed and spread over the refit interval at n. So
    per suggestion = suggest + observe + refit / interval; every part is printed.
    """
    from tiangou.bo.study import Trial

    print(f"== time per suggestion over all {space.size} candidates, refits included "
          f"(OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}; goals: ≤ 20 ms at n = 200, ≤ 100 ms at 1000) ==")
    obj = SyntheticObjective(space, "ppo_like", seed=0)
    for label, spec in variants.items():
        overrides = dict(spec)
        if overrides.pop("mode", "full") != "full":
            continue
        for n in sizes:
            gp = GPConfig(**overrides)
            study = Study(space, gp, seed=0)
            rng = np.random.default_rng(1)
            for i in rng.choice(space.size, n, replace=False):
                y = float(obj.values[i]) + NOISE_SD * float(rng.standard_normal())
                study.gp.add(int(i), y)
                study.trials.append(Trial(len(study.trials), int(i), space.config(int(i)), "complete", y))

            _refit(study, gp)  # the state after n trials; the next refit starts warm from it
            t_refit = _refit(study, gp)
            study.gp_config = gp.model_copy(update={"fit": False})
            t_s, t_o = [], []
            for _ in range(window):
                t0 = time.perf_counter()
                [trial] = study.suggest_trials(1)
                t1 = time.perf_counter()
                study.observe(trial.config, obj(trial.config, rng))
                t_s.append(t1 - t0)
                t_o.append(time.perf_counter() - t1)
            every = refit_interval(gp, n)
            total = np.mean(t_s) + np.mean(t_o) + (t_refit / every if gp.fit else 0.0)
            print(f"   {label:10s} n={n:5d}: suggest {np.mean(t_s) * 1e3:6.1f} ms + observe {np.mean(t_o) * 1e3:5.1f} ms"
                  f" + refit {t_refit * 1e3:7.0f} ms / {every:3d} = {total * 1e3:6.1f} ms per suggestion")


# ---- 2. simple regret ----------------------------------------------------------------------------------

OBJECTIVES = ("ppo_like", "gp_sample", "bumps", "branin", "hartmann6", "levy")
NOISE_SD = 0.05
#: the platform's study variants: label -> keyword overrides of GPConfig, plus an optional "mode"
#: the study variants: the platform's default; Thompson sampling over the whole grid as the paper does it with
#: the fitted RBF of the earlier default (ts-full); the paper's raw-return prior without fitting (paper); the
#: hierarchical mode; log EI in place of Thompson sampling (logei)
PAPER_TS = {"kernel": "rbf", "acquisition": "thompson", "init_design": "thompson", "init_trials": 5}
VARIANTS: dict[str, dict] = {"default": {}, "ts-full": dict(PAPER_TS),
                             "paper": {**PAPER_TS, "prior": "paper", "fit": False},
                             "hier": {"mode": "hierarchical"}, "logei": {"acquisition": "logei"}}
OPTUNA_SAMPLERS = ("gp", "tpe")
TIE = 0.01  # regret differences this small are ties (the noise sd is 0.05)
ROOT = Path(__file__).resolve().parents[1]
OPTUNA_VENV = ROOT / ".tiangou" / "venv-bench-optuna"
OPTUNA_CACHE = ROOT / ".tiangou" / "bench" / "optuna"
OPTUNA_SCRIPT = Path(__file__).resolve().with_name("optuna_trials.py")


def _study(space: SearchSpace, spec: dict, seed: int) -> Study:
    overrides = dict(spec)
    mode = overrides.pop("mode", "full")
    gp = GPConfig(**overrides)
    if mode == "hierarchical":  # the paper's phases: 8 network trials, 20 PPO trials, then the pool of 28
        return Study(space, gp, "hierarchical", HierarchicalConfig(arch_trials=8, ppo_trials=20), seed=seed)
    return Study(space, gp, mode, seed=seed)


def _one_run(args: tuple[str, int, str, dict | None]) -> dict:
    """One (objective, seed, method) run of 40 trials, q = 1: simple regret after each trial, timings.

    ``method`` is "random" (``spec`` None) or a study variant's label (``spec``: its VARIANTS entry).
    ``s_per_suggestion``: mean wall seconds of the optimiser per trial (suggest + observe, the
    objective excluded); ``s_suggest``: of the suggest alone.
    """
    name, seed, method, spec = args
    space = SearchSpace.from_yaml()
    obj = SyntheticObjective(space, name, seed=seed, noise_sd=NOISE_SD, divergence=True)
    noise = np.random.default_rng([seed, 99])
    best, regret = -np.inf, []
    trials = max(CHECKPOINTS)
    if spec is None:
        t0 = time.perf_counter()
        order = np.random.default_rng([seed, 7]).choice(space.size, trials, replace=False)
        dt = (time.perf_counter() - t0) / trials
        for i in order:
            v = obj.true_value(int(i))
            best = max(best, v) if np.isfinite(v) else best
            regret.append(obj.best_value - best)
        return {"regret": regret, "s_per_suggestion": dt, "s_suggest": dt}
    study = _study(space, spec, seed)
    t_suggest, t_all = [], []
    while len(study.trials) < trials:
        t0 = time.perf_counter()
        [cfg] = study.suggest(1)
        t1 = time.perf_counter()
        value = obj(cfg, noise)
        t2 = time.perf_counter()
        study.observe(cfg, value)
        t_suggest.append(t1 - t0)
        t_all.append(t1 - t0 + time.perf_counter() - t2)
        v = obj.true_value(space.index_of(cfg))
        best = max(best, v) if np.isfinite(v) else best
        regret.append(obj.best_value - best)
    return {"regret": regret, "s_per_suggestion": float(np.mean(t_all)), "s_suggest": float(np.mean(t_suggest))}


# ---- the Optuna baselines (a throw-away venv of their own; optuna is no dependency of the project) ---------

def _run_quiet(cmd: list[str], timeout: float) -> subprocess.CompletedProcess:
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    if out.returncode:
        tail = (out.stderr or out.stdout).strip().splitlines()[-1:] or [f"exit {out.returncode}"]
        raise RuntimeError(f"{Path(cmd[0]).name} {' '.join(cmd[1:4])}: {tail[0]}")
    return out


def _optuna_version(python: Path) -> str | None:
    out = subprocess.run([str(python), "-c", "import optuna; print(optuna.__version__)"],
                         capture_output=True, text=True, timeout=300, cwd=ROOT)
    return out.stdout.strip() if out.returncode == 0 and out.stdout.strip() else None


def optuna_python(requirement: str = "optuna") -> tuple[Path, str] | None:
    """(python, optuna version) of the throw-away venv at .tiangou/venv-bench-optuna, made on first use.

    The venv sees the project venv's site-packages and the project root through a .pth file, so
    numpy, scipy and torch (GPSampler needs it) are the project's and pip installs only what
    is missing (optuna, colorlog). None, with a message, when that fails (e.g. offline).
    """
    python = OPTUNA_VENV / "bin" / "python"
    try:
        if not python.exists():
            print(f"creating the throw-away venv {OPTUNA_VENV.relative_to(ROOT)} for the Optuna baselines")
            try:
                _run_quiet([sys.executable, "-m", "venv", str(OPTUNA_VENV)], timeout=600)
            except Exception:
                shutil.rmtree(OPTUNA_VENV, ignore_errors=True)
                raise
        site = _run_quiet([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          timeout=120).stdout.strip()
        ours = sysconfig.get_paths()
        lines = list(dict.fromkeys([ours["purelib"], ours["platlib"], str(ROOT)]))
        pth = Path(site) / "tiangou-project.pth"
        if not pth.exists() or pth.read_text().splitlines() != lines:
            pth.write_text("\n".join(lines) + "\n")
        version = _optuna_version(python)
        if version is None:
            print(f"installing {requirement} into {OPTUNA_VENV.relative_to(ROOT)} (once)")
            _run_quiet([str(python), "-m", "pip", "install", "-q", "--disable-pip-version-check", requirement],
                       timeout=1200)
            version = _optuna_version(python)
            if version is None:
                raise RuntimeError("optuna does not import after its install")
        return python, version
    except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
        print(f"optuna not available ({exc}): skipping the Optuna columns")
        return None


@functools.cache
def _fingerprint(name: str, seed: int) -> str:
    """A digest of objective ``name`` (seed ``seed``) over the grid and of the Optuna script."""
    obj = SyntheticObjective(SearchSpace.from_yaml(), name, seed=seed, noise_sd=NOISE_SD, divergence=True)
    h = hashlib.sha1(OPTUNA_SCRIPT.read_bytes())
    h.update(np.round(obj.values, 9).tobytes())
    h.update(obj.diverges.tobytes())
    return h.hexdigest()[:10]


def _optuna_cache_file(name: str, seed: int, sampler: str, trials: int, version: str) -> Path:
    """The cache file of one Optuna run: (objective, seed, sampler, trials, noise, optuna version) and a
    fingerprint of the objective's values and the script, so a changed definition is not served stale."""
    return OPTUNA_CACHE / (f"{name}-seed{seed}-{sampler}-t{trials}-noise{NOISE_SD:g}-optuna{version}-"
                           f"{_fingerprint(name, seed)}.json")


def _optuna_chunk(args: tuple[str, str, str, list[int], int]) -> list[dict]:
    """Optuna runs of one objective and sampler over some seeds: one subprocess with the venv's python."""
    python, name, sampler, seeds, trials = args
    cmd = [python, str(OPTUNA_SCRIPT), "--objective", name, "--sampler", sampler, "--trials", str(trials),
           "--noise-sd", str(NOISE_SD)] + [a for s in seeds for a in ("--seed", str(s))]
    return json.loads(_run_quiet(cmd, timeout=3600 * len(seeds)).stdout)


# ---- the table ------------------------------------------------------------------------------------------

def _stats(R: np.ndarray) -> dict[str, dict[str, float]]:
    return {str(c): {"median": float(np.median(R[:, c - 1])), "q25": float(np.percentile(R[:, c - 1], 25)),
                     "q75": float(np.percentile(R[:, c - 1], 75))} for c in CHECKPOINTS}


def _verdict(methods: dict[str, dict], tie: float = TIE) -> tuple[bool | None, str]:
    """Is ``default``'s median at 40 ≤ both Optuna medians and below random, and at 10/20 not worse?"""
    if "default" not in methods:
        return None, "no 'default' variant in this run"
    med = {m: {c: r["checkpoints"][str(c)]["median"] for c in CHECKPOINTS} for m, r in methods.items()}
    d = med["default"]
    optuna = [m for m in ("optuna-gp", "optuna-tpe") if m in med]
    fails, parts = [], []
    for m in optuna:
        parts.append(f"{m} {med[m][40]:.3f}")
        if d[40] > med[m][40] + tie:
            fails.append(f"@40 {d[40]:.3f} > {m} {med[m][40]:.3f}")
        for c in (10, 20):
            if d[c] > med[m][c] + tie:
                fails.append(f"@{c} {d[c]:.3f} > {m} {med[m][c]:.3f}")
    if "random" in med:
        parts.append(f"random {med['random'][40]:.3f}")
        if not (d[40] < med["random"][40] - tie or d[40] <= tie):
            fails.append(f"@40 {d[40]:.3f} not below random {med['random'][40]:.3f}")
    missing = "" if optuna else " [no Optuna columns]"
    head = f"default @40 {d[40]:.3f} vs {', '.join(parts)}; @10 {d[10]:.3f}, @20 {d[20]:.3f} (ties ±{tie:g})"
    return not fails, head + (": yes" if not fails else ": NO (" + "; ".join(fails) + ")") + missing


def _print_table(name: str, span: float, methods: dict[str, dict], seeds: int, secs: float) -> None:
    print(f"-- {name} (values span {span:.2f} over the grid; regret median [q25–q75] over {seeds} seeds; "
          f"{secs:.0f} s)")
    print("   " + f"{'method':11s}" + "".join(f"{'@' + str(c):>22s}" for c in CHECKPOINTS) + f"{'s/trial':>10s}")
    for m, r in methods.items():
        cells = "".join(f"{q['median']:8.3f} [{q['q25']:.3f}–{q['q75']:.3f}]".rjust(22)
                        for q in (r["checkpoints"][str(c)] for c in CHECKPOINTS))
        n = len(r["regret"])
        tag = "" if n == seeds else f"  ({n} seeds)"
        print(f"   {m:11s}{cells}{r['s_per_suggestion']:10.4f}{tag}")


def bench_regret(seeds: int, jobs: int, variants: dict[str, dict], objectives: list[str], optuna: bool = True,
                 out: Path | None = None, optuna_requirement: str = "optuna") -> dict:
    """Regret of random search, the study variants and the Optuna samplers on ``objectives``."""
    trials = max(CHECKPOINTS)
    print(f"== simple regret (true optimum − best true value found) after {'/'.join(map(str, CHECKPOINTS))} "
          f"trials, {seeds} seeds, noise sd {NOISE_SD} ==")
    print("   study variants: " + "; ".join(f"{k} {v or '(defaults)'}" for k, v in variants.items()))
    space = SearchSpace.from_yaml()
    venv = optuna_python(optuna_requirement) if optuna else None
    version = venv[1] if venv else None
    if venv:
        print(f"   Optuna {version} (venv {OPTUNA_VENV.relative_to(ROOT)}; cache {OPTUNA_CACHE.relative_to(ROOT)})")
    methods = ["random", *variants] + ([f"optuna-{s}" for s in OPTUNA_SAMPLERS] if venv else [])
    results: dict = {"meta": {"seeds": seeds, "trials": trials, "checkpoints": list(CHECKPOINTS),
                              "noise_sd": NOISE_SD, "optuna": version, "variants": variants, "tie": TIE,
                              "s_per_suggestion": "mean optimiser wall seconds per trial (suggest + observe, "
                                                  "or Optuna's tell + ask + suggest_*), objective excluded"},
                     "objectives": {}}
    with ProcessPoolExecutor(jobs) as pool:
        # everything is submitted at once (the pool stays busy), then collected objective by objective
        futures: dict[str, dict[str, list]] = {}
        cached: dict[str, dict[str, dict[int, dict]]] = {}
        for name in objectives:
            futures[name] = {m: [] for m in methods}
            for m in ["random", *variants]:
                futures[name][m] = [pool.submit(_one_run, (name, s, m, None if m == "random" else variants[m]))
                                    for s in range(seeds)]
            cached[name] = {}
            for sampler in (OPTUNA_SAMPLERS if venv else ()):
                have, missing = {}, []
                for s in range(seeds):
                    f = _optuna_cache_file(name, s, sampler, trials, version)
                    if f.exists():
                        have[s] = json.loads(f.read_text())
                    else:
                        missing.append(s)
                cached[name][sampler] = have
                step = max(1, -(-len(missing) // jobs))
                futures[name][f"optuna-{sampler}"] = [
                    (missing[k:k + step], pool.submit(_optuna_chunk, (str(venv[0]), name, sampler,
                                                                      missing[k:k + step], trials)))
                    for k in range(0, len(missing), step)]
        t_prev = time.perf_counter()
        for name in objectives:
            span = float(np.ptp(SyntheticObjective(space, name, seed=0).values))
            per: dict[str, dict] = {}
            for m in methods:
                if m.startswith("optuna-"):
                    sampler = m.removeprefix("optuna-")
                    runs = dict(cached[name][sampler])
                    for chunk, fut in futures[name][m]:
                        try:
                            for s, r in zip(chunk, fut.result(), strict=True):
                                runs[s] = r
                                f = _optuna_cache_file(name, s, sampler, trials, version)
                                f.parent.mkdir(parents=True, exist_ok=True)
                                f.write_text(json.dumps(r))
                        except Exception as exc:  # a failed Optuna run costs its column, not the bench
                            print(f"   {m} on {name}, seeds {chunk}: failed ({exc})")
                    rows = [runs[s] for s in sorted(runs)]
                else:
                    rows = [f.result() for f in futures[name][m]]
                if not rows:
                    continue
                R = np.array([r["regret"] for r in rows])
                per[m] = {"regret": R.tolist(), "checkpoints": _stats(R),
                          "s_per_suggestion": float(np.mean([r["s_per_suggestion"] for r in rows]))}
                for key in ("s_suggest", "distinct", "failed"):
                    if key in rows[0]:
                        per[m][key] = float(np.mean([r[key] for r in rows]))
            now = time.perf_counter()
            ok, line = _verdict(per)
            results["objectives"][name] = {"span": span, "methods": per, "verdict": ok, "summary": line}
            _print_table(name, span, per, seeds, now - t_prev)
            t_prev = now
    print("== summary: default's median regret ≤ both Optuna medians and below random at 40, "
          "not worse than Optuna at 10/20 ==")
    for name, r in results["objectives"].items():
        print(f"   {name:10s} {r['summary']}")
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(results, indent=1))
        print(f"   results: {out}")
    return results


def parse_variant(text: str) -> tuple[str, dict]:
    """``LABEL:key=value,key=value`` (values read as YAML scalars) -> (label, overrides)."""
    label, colon, rest = text.partition(":")
    label = label.strip()
    if not colon or not label:
        raise ValueError(f"--variant {text!r}: expected LABEL:key=value,key=value")
    overrides: dict = {}
    for item in re.split(r",(?=\s*[A-Za-z_]\w*\s*=)", rest):
        if not item.strip():
            continue
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise ValueError(f"--variant {text!r}: {item!r} is not key=value")
        overrides[key.strip()] = yaml.safe_load(value) if value.strip() else None
    return label, overrides


def _check_variant(label: str, spec: dict) -> None:
    if label == "random" or label.startswith("optuna-"):
        raise ValueError(f"variant label {label!r} is taken by a baseline")
    overrides = dict(spec)
    if overrides.pop("mode", "full") not in ("full", "hierarchical"):
        raise ValueError(f"variant {label!r}: mode must be 'full' or 'hierarchical'")
    try:
        GPConfig(**overrides)
    except ValidationError as exc:
        raise ValueError(f"variant {label!r}: {exc}") from None


def bench_throughput(trials: int, work_s: float) -> None:
    os.environ.setdefault("TIANGOU_HOME", tempfile.mkdtemp(prefix="tiangou-bench-bo-"))
    home = os.environ["TIANGOU_HOME"]
    os.environ.setdefault("MLFLOW_TRACKING_URI", f"sqlite:///{home}/mlflow.db")
    os.environ.setdefault("PREFECT_HOME", f"{home}/prefect")
    os.environ.setdefault("PREFECT_SERVER_EPHEMERAL_STARTUP_TIMEOUT_SECONDS", "120")
    from tasks.settings import configure_environment

    configure_environment()
    from prefect_dask import DaskTaskRunner

    from flows.bo import bo_flow
    from tasks.dask_setup import shared_prefect_api, worker_env

    shared_prefect_api()
    print(f"== trial throughput: {trials} synthetic trials burning {work_s} s CPU each ==")
    for workers in (1, 2):
        runner = DaskTaskRunner(cluster_class="distributed.LocalCluster", cluster_kwargs={
            "n_workers": workers, "threads_per_worker": 1, "processes": True, "dashboard_address": None,
            "host": "127.0.0.1", "env": worker_env()})
        overrides = ["bo.objective=synthetic", f"bo.synthetic.work_s={work_s}", f"bo.trials={trials}",
                     f"bo.workers={workers}", f"bo.study=throughput{workers}", "bo.resume=false", "bo.gp.fit=false"]
        t0 = time.perf_counter()
        out = bo_flow.with_options(task_runner=runner)(None, overrides)
        wall = time.perf_counter() - t0
        print(f"{workers} Dask worker(s): {out['trials']} trials in {wall:6.1f} s (incl. cluster start) = "
              f"{60 * out['trials'] / wall:5.1f} trials/min; ideal {60 * workers / work_s:5.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="seeds of the regret runs")
    ap.add_argument("--jobs", type=int, default=2, help="processes for the regret runs")
    ap.add_argument("--variant", action="append", default=[], metavar="LABEL:key=value,...",
                    help="add or replace a study variant (GPConfig overrides, values as YAML scalars; mode=hierarchical)")
    ap.add_argument("--only-variants", help="comma-separated labels of the study variants to run")
    ap.add_argument("--objectives", help=f"comma-separated, of {','.join(OBJECTIVES)} (default: all)")
    ap.add_argument("--no-optuna", action="store_true", help="no Optuna columns")
    ap.add_argument("--optuna-requirement", default="optuna", help="what pip installs into the Optuna venv")
    ap.add_argument("--out", type=Path, default=ROOT / ".tiangou" / "bench" / "bo-regret.json",
                    help="the regret results as JSON")
    ap.add_argument("--trials", type=int, default=12, help="trials of the throughput runs")
    ap.add_argument("--work-s", type=float, default=2.0)
    ap.add_argument("--skip-latency", action="store_true")
    ap.add_argument("--skip-regret", action="store_true")
    ap.add_argument("--skip-throughput", action="store_true")
    args = ap.parse_args()
    variants = {k: dict(v) for k, v in VARIANTS.items()}
    try:
        for text in args.variant:
            label, spec = parse_variant(text)
            variants[label] = spec
        if args.only_variants:
            only = [v.strip() for v in args.only_variants.split(",") if v.strip()]
            unknown = [v for v in only if v not in variants]
            if unknown:
                raise ValueError(f"--only-variants: unknown {unknown} (known: {', '.join(variants)})")
            variants = {k: variants[k] for k in only}
        for label, spec in variants.items():
            _check_variant(label, spec)
        objectives = list(OBJECTIVES)
        if args.objectives:
            objectives = [o.strip() for o in args.objectives.split(",") if o.strip()]
            unknown = [o for o in objectives if o not in NAMES]
            if unknown:
                raise ValueError(f"--objectives: unknown {unknown} (known: {', '.join(NAMES)})")
    except ValueError as exc:
        ap.error(str(exc))
    space = SearchSpace.from_yaml()
    if not args.skip_latency:
        bench_latency(space, variants)
    if not args.skip_regret:
        bench_regret(args.seeds, args.jobs, variants, objectives, not args.no_optuna, args.out,
                     args.optuna_requirement)
    if not args.skip_throughput:
        bench_throughput(args.trials, args.work_s)


if __name__ == "__main__":
    main()
