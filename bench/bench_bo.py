"""Benchmarks of the Bayesian optimisation (prints figures; no asserts).

1. Suggestion latency over all 64,512 candidates at n = 50, 200, 1000 observations (goals:
   ≤ 20 ms at 200, ≤ 100 ms at 1000): one exact joint posterior draw + masked argmax, and a
   batch of q = 4; the O(n²) observe (incremental factor) too.
2. Simple regret after 10/20/40 trials on the synthetic objectives (tiangou.bo.synthetic) over the
   same grid, median over the seeds: random search; Thompson sampling over all 64,512 with fixed
   (ts-fixed) or fitted (ts-fit) hyperparameters; the hierarchical mode (ts-hier).
3. Trial throughput of the bo flow with 1 and 2 Dask workers (synthetic trials burning
   ``--work-s`` seconds of CPU each, so the figure is about the runner, not the objective).

    .venv/bin/python bench/bench_bo.py [--seeds 10] [--skip-regret] [--skip-throughput]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tiangou.bo import (  # noqa: E402
    GPConfig,
    GridGP,
    HierarchicalConfig,
    KernelParams,
    SearchSpace,
    Study,
    SyntheticObjective,
)
from tiangou.bo.thompson import thompson_batch  # noqa: E402

CHECKPOINTS = (10, 20, 40)


def bench_latency(space: SearchSpace, reps: int = 20) -> None:
    print("== suggestion latency over all", space.size, "candidates (median of", reps, "calls) ==")
    obj = SyntheticObjective(space, "ppo_like", seed=0)
    rng = np.random.default_rng(0)
    for n in (50, 200, 1000):
        gp = GridGP(space, KernelParams(1.0, np.full(len(space.shape), 0.5)), 0.01, prior="standardised")
        idx = rng.choice(space.size, n, replace=False)
        t_add = []
        for i in idx:
            t0 = time.perf_counter()
            gp.add(int(i), float(obj.values[i]))
            t_add.append(time.perf_counter() - t0)
        allowed = np.ones(space.size, dtype=bool)
        allowed[idx] = False
        row = {}
        for q in (1, 4):
            thompson_batch(gp, q, rng, allowed)  # warm
            ts = []
            for _ in range(reps):
                t0 = time.perf_counter()
                thompson_batch(gp, q, rng, allowed)
                ts.append(time.perf_counter() - t0)
            row[q] = statistics.median(ts) * 1e3
        print(f"n={n:5d}: suggest q=1 {row[1]:7.2f} ms   q=4 {row[4]:7.2f} ms   "
              f"observe (last 10%) {statistics.median(t_add[-max(1, n // 10):]) * 1e3:6.2f} ms")


def _one_run(args: tuple[str, int, str]) -> list[float]:
    """Simple regret after each trial (40 trials, q = 1) of one (objective, seed, method)."""
    name, seed, method = args
    space = SearchSpace.from_yaml()
    obj = SyntheticObjective(space, name, seed=seed, noise_sd=0.05, divergence=True)
    noise = np.random.default_rng([seed, 99])
    best, regret = -np.inf, []
    if method == "random":
        order = np.random.default_rng([seed, 7]).choice(space.size, max(CHECKPOINTS), replace=False)
        for i in order:
            v = obj.true_value(int(i))
            best = max(best, v) if np.isfinite(v) else best
            regret.append(obj.best_value - best)
        return regret
    gp = GPConfig(fit=(method != "ts-fixed"))
    if method == "ts-hier":  # the paper's phases: 8 network trials, 20 PPO trials, then the pool of 28
        study = Study(space, gp, "hierarchical", HierarchicalConfig(arch_trials=8, ppo_trials=20), seed=seed)
    else:
        study = Study(space, gp, seed=seed)
    while len(study.trials) < max(CHECKPOINTS):
        [cfg] = study.suggest(1)
        study.observe(cfg, obj(cfg, noise))
        v = obj.true_value(space.index_of(cfg))
        best = max(best, v) if np.isfinite(v) else best
        regret.append(obj.best_value - best)
    return regret


def bench_regret(seeds: int, jobs: int) -> None:
    print(f"== simple regret (true optimum − best true value found), median over {seeds} seeds ==")
    methods = ("random", "ts-fixed", "ts-fit", "ts-hier")
    for name in ("ppo_like", "gp_sample", "bumps"):
        span = np.ptp(SyntheticObjective(SearchSpace.from_yaml(), name, seed=0).values)
        work = [(name, s, m) for m in methods for s in range(seeds)]
        t0 = time.perf_counter()
        with ProcessPoolExecutor(jobs) as pool:
            results = list(pool.map(_one_run, work))
        print(f"-- {name} (values span ≈ {span:.2f}; {time.perf_counter() - t0:.0f} s)")
        for k, m in enumerate(methods):
            R = np.array(results[k * seeds:(k + 1) * seeds])
            cells = "  ".join(f"@{c}: {np.median(R[:, c - 1]):.3f}" for c in CHECKPOINTS)
            print(f"   {m:9s} {cells}")


def bench_throughput(trials: int, work_s: float) -> None:
    os.environ.setdefault("TIANGOU_HOME", tempfile.mkdtemp(prefix="tiangou-bench-bo-"))
    home = os.environ["TIANGOU_HOME"]
    os.environ.setdefault("MLFLOW_TRACKING_URI", f"sqlite:///{home}/mlflow.db")
    os.environ.setdefault("PREFECT_HOME", f"{home}/prefect")
    os.environ.setdefault("PREFECT_SERVER_EPHEMERAL_STARTUP_TIMEOUT_SECONDS", "120")
    from tasks.settings import configure_environment

    configure_environment()
    from prefect_dask import DaskTaskRunner

    from flows.bo import bo_flow, shared_prefect_api
    from flows.runners import worker_env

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
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2, help="processes for the regret runs")
    ap.add_argument("--trials", type=int, default=12, help="trials of the throughput runs")
    ap.add_argument("--work-s", type=float, default=2.0)
    ap.add_argument("--skip-latency", action="store_true")
    ap.add_argument("--skip-regret", action="store_true")
    ap.add_argument("--skip-throughput", action="store_true")
    args = ap.parse_args()
    space = SearchSpace.from_yaml()
    if not args.skip_latency:
        bench_latency(space)
    if not args.skip_regret:
        bench_regret(args.seeds, args.jobs)
    if not args.skip_throughput:
        bench_throughput(args.trials, args.work_s)


if __name__ == "__main__":
    main()
