"""Wall time of the quick transfer flow, cold and fully cached, and its orchestration overhead.

Runs `tiangou run transfer --preset quick` twice in a fresh state folder (so the first run is
cold and the second all cache hits) and prints, per run: the wall time of the process, the sum of
the stages' own times (from the flow's summary.json), and the difference — the orchestration
overhead (process start, Prefect's ephemeral server, MLflow bookkeeping).

    .venv/bin/python bench/bench_flow.py [--set section.key=value ...]
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run_once(env: dict[str, str], extra: list[str]) -> tuple[float, list[dict]]:
    cmd = [str(Path(sys.executable).parent / "tiangou"), "run", "transfer", "--preset", "quick", *extra]
    start = time.perf_counter()
    out = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if out.returncode != 0:
        sys.exit(f"flow failed:\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}")
    from mlflow import MlflowClient

    c = MlflowClient(env["MLFLOW_TRACKING_URI"])
    exp = c.get_experiment_by_name("tiangou-transfer")
    run = c.search_runs([exp.experiment_id], order_by=["attributes.start_time DESC"], max_results=1,
                        filter_string="tags.mlflow.runName = 'transfer:quick'")[0]
    path = c.download_artifacts(run.info.run_id, "summary.json", tempfile.mkdtemp())
    return wall, json.loads(Path(path).read_text())


def main() -> None:
    extra = []
    for i, a in enumerate(sys.argv[1:]):
        if a == "--set":
            extra += ["--set", sys.argv[i + 2]]
    state = Path(tempfile.mkdtemp(prefix="tiangou-bench-flow-"))
    env = dict(os.environ, TIANGOU_HOME=str(state), PREFECT_HOME=str(state / "prefect"),
               MLFLOW_TRACKING_URI=f"sqlite:///{state / 'mlflow.db'}")
    env.pop("PREFECT_API_URL", None)
    print(f"quick transfer flow, state in {state}")
    print(f"{'run':<8}{'wall [s]':>10}{'stages [s]':>12}{'overhead [s]':>14}  cached stages")
    for label in ("cold", "cached"):
        wall, rows = run_once(env, extra)
        stages = sum(r["seconds"] for r in rows)
        cached = ",".join(r["stage"] for r in rows if r["cached"]) or "-"
        print(f"{label:<8}{wall:>10.1f}{stages:>12.1f}{wall - stages:>14.1f}  {cached}")
        for r in rows:
            state = "skipped" if r.get("skipped") else "cached" if r["cached"] else "run"
            print(f"          {r['stage']:<10}{r['seconds']:>8.1f} s  {state}")


if __name__ == "__main__":
    main()
