"""The platform on its service stack (``tiangou services up``): BO trials/hour on 1 and 2 Dask workers, and the
quick transfer flow's cached rerun against the servers beside the embedded default.

Starts a stack of its own (free ports, throw-away PostgreSQL databases, a temporary state folder), runs, prints,
and stops it. Needs PostgreSQL on 127.0.0.1:5432 (``--postgres``).

    .venv/bin/python bench/bench_services.py [--trials 8] [--objective train|synthetic] [--skip-flow]

- BO: the same study (``bo.objective``; ``train`` = a short PPO training per trial) run once with
  ``bo.workers=1`` (trials in the flow's process) and once on the stack's two Dask workers; trials/hour
  from each study's wall time. Goal: 2 workers ≥ 1.7× one.
- Flow: ``tiangou run transfer --preset quick`` cold, then again (every stage a cache hit), against the stack
  and against the embedded default (ephemeral Prefect, SQLite MLflow). Goal: cached rerun ≤ 5 s on the stack.
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
BIN = Path(sys.executable).parent


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def timed(cmd: list[str], env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    out = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        sys.exit(f"{' '.join(cmd[:4])} failed:\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}")
    return wall


def clean_env(home: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PREFECT_", "MLFLOW_", "TIANGOU_"))}
    env["TIANGOU_HOME"] = str(home)
    return env


def flow_runs(uri: str) -> set[tuple[str, str, int]]:
    """(run name, status, how many) of every run of the transfer experiment on store ``uri``."""
    from collections import Counter

    from mlflow import MlflowClient

    c = MlflowClient(uri)
    exp = c.get_experiment_by_name("tiangou-transfer")
    runs = c.search_runs([exp.experiment_id], max_results=5000)
    counts = Counter((r.info.run_name, r.info.status) for r in runs)
    return {(name, status, n) for (name, status), n in counts.items()}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--postgres", default="postgresql://postgres@127.0.0.1:5432")
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--objective", choices=["train", "synthetic"], default="train")
    ap.add_argument("--trial-steps", type=int, default=4096, help="env steps of each training trial")
    ap.add_argument("--skip-flow", action="store_true")
    ap.add_argument("--skip-bo", action="store_true")
    ap.add_argument("--flow-on", default="stack,embedded", help="where the quick flow runs (comma list)")
    args = ap.parse_args()

    from tasks.services import StackConfig, down, drop_database, postgres_reachable, up

    why = postgres_reachable(args.postgres)
    if why:
        sys.exit(why)
    tmp = Path(tempfile.mkdtemp(prefix="tiangou-bench-services-"))
    tag = uuid.uuid4().hex[:8]
    cfg = StackConfig(postgres=args.postgres, mlflow_db=f"tiangou_bench_mlflow_{tag}",
                      prefect_db=f"tiangou_bench_prefect_{tag}", mlflow_port=free_port(), prefect_port=free_port(),
                      dask_port=free_port(), dask_dashboard_port=free_port(), home=str(tmp / "services"))
    os.environ["TIANGOU_HOME"] = str(tmp / "stack")
    t0 = time.perf_counter()
    up(cfg, echo=lambda m: None)
    print(f"stack up in {time.perf_counter() - t0:.1f} s ({', '.join(f'{k}={v}' for k, v in cfg.env().items())})")
    try:
        stack_env = {**clean_env(tmp / "stack"), **cfg.env()}
        tiangou = str(BIN / "tiangou")
        if not args.skip_bo:
            sets = [f"bo.objective={args.objective}", "bo.gp.fit=false"]
            if args.objective == "train":
                sets += [f"bo.train.total_env_steps={args.trial_steps}", "bo.train.num_envs=4",
                         "bo.train.num_steps_per_env=64", "bo.train.eval_episodes=2", "bo.train.eval_max_steps=100"]
            else:
                sets += ["bo.synthetic.work_s=2.0", "bo.synthetic.divergence=false"]
            rates = {}
            for workers in (1, 2):
                cmd = [tiangou, "bo", "--trials", str(args.trials),
                       *[a for s in [*sets, f"bo.workers={workers}", f"bo.study=bench-w{workers}"]
                         for a in ("--set", s)]]
                wall = timed(cmd, {**stack_env, "OMP_NUM_THREADS": "1"})
                rates[workers] = args.trials / wall * 3600
                where = "the flow's process" if workers == 1 else "the stack's 2 Dask workers"
                print(f"BO ({args.objective}, {args.trials} trials) on {where}: {wall:.1f} s, "
                      f"{rates[workers]:.0f} trials/hour")
            print(f"BO speed-up, 2 workers / 1: {rates[2] / rates[1]:.2f}x (goal >= 1.7x)")
        if not args.skip_flow:
            flow = [tiangou, "run", "transfer", "--preset", "quick"]
            recorded = {}
            where = {"stack": stack_env, "embedded": clean_env(tmp / "embedded")}
            for label, env in ((k, where[k]) for k in args.flow_on.split(",")):
                cold = timed(flow, env)
                cached = timed(flow, env)
                print(f"quick flow, {label}: cold {cold:.1f} s, cached rerun {cached:.1f} s"
                      + (" (goal <= 5 s)" if label == "stack" else ""))
                uri = env.get("MLFLOW_TRACKING_URI") or f"sqlite:///{tmp / 'embedded' / 'mlflow.db'}"
                recorded[label] = flow_runs(uri)
            if len(recorded) < 2:
                return
            same = recorded["stack"] == recorded["embedded"]
            print(f"runs recorded per flow (name, status), stack vs embedded: {'identical' if same else 'DIFFERENT'}"
                  f" ({len(recorded['stack'])} runs over both flows)")
            if not same:
                print(f"  stack only: {sorted(recorded['stack'] - recorded['embedded'])}\n"
                      f"  embedded only: {sorted(recorded['embedded'] - recorded['stack'])}")
    finally:
        down(cfg, echo=lambda m: None)
        for db in (cfg.mlflow_db, cfg.prefect_db):
            drop_database(args.postgres, db)


if __name__ == "__main__":
    main()
