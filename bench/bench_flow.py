"""Reruns from the CLI: wall time and where it goes, for a fully cached quick flow, one cached stage and a deploy.

In one run, each command ``--repeat`` times (median and each), in a state folder of its own:

1. ``tiangou run transfer --preset quick``, fully cached (a first, cold run fills the cache when the
   folder does not hold it yet; its time is printed too);
   then the same with Prefect's ephemeral server started per command (``TIANGOU_PREFECT_SERVER=ephemeral``),
   which is what the local server saves;
2. ``tiangou stage evaluate --cached``, and ``tiangou evaluate --alias candidate`` on the version the flow
   evaluated already;
3. ``tiangou deploy --version N`` of a paper-size policy ([1024, 1024] actor, TorchScript + ONNX + clips,
   registered in the folder's MLflow store) to a ``tiangou robot-agent`` process over UDP multicast, in a
   network namespace this script makes (root only; skipped otherwise);
4. with ``--stack``: a service stack of its own (``tiangou services up`` on free ports and throw-away
   PostgreSQL databases, sharing the state folder), the same cached flow against it, then the stack down.

Each command writes its phases (``TIANGOU_TIMINGS``, :mod:`tasks.timings`): start-up (interpreter and CLI
imports), Prefect server (reuse or start), stores, the command's imports, orchestration (the Prefect flow
run around the flow body, and the body's own work outside its stages: config, runs, records), stages
(their wall time as the flow's summary reports it), tracking (MLflow calls, inside and outside the
stages) and exit. Goals on this machine: cached quick flow ≤ 5 s, cached stage ≤ 3 s, deploy ≤ 3 s.

    .venv/bin/python bench/bench_flow.py [--repeat 3] [--state DIR] [--stack | --stack-only] [--project DIR] [--skip-deploy]

``--project DIR`` runs another checkout's CLI (e.g. the code before a change) with this venv; a checkout
without :mod:`tasks.timings` gives wall times only. The local Prefect server the CLI starts is stopped at
the end (``tiangou prefect-server stop``).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
URL = "udpm://239.255.76.67:7667?ttl=0"
QUICK = ["--preset", "quick"]


def cli(project: Path, args: list[str], env: dict[str, str], timings: Path | None = None) -> tuple[float, dict, str]:
    """Run ``tiangou ARGS`` from checkout ``project``; (wall [s], its timings or {}, stdout)."""
    run_env = {**env, "PYTHONPATH": str(project), "COLUMNS": "200"}
    if timings is not None:
        run_env["TIANGOU_TIMINGS"] = str(timings)
        timings.unlink(missing_ok=True)
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "flows.cli", *args], env=run_env, cwd=project, capture_output=True,
                         text=True)
    wall = time.perf_counter() - start
    if out.returncode != 0:
        sys.exit(f"tiangou {' '.join(args)} failed:\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}")
    data = json.loads(timings.read_text()) if timings is not None and timings.exists() else {}
    return wall, data, out.stdout


def breakdown(wall: float, t: dict) -> dict[str, float]:
    """The phases of one command (module docstring) from its timings file; they add up to ``wall``."""
    if not t:
        return {}
    p, m = t["phases"], t["marks"]
    startup = m["main"] - m["process_start"]
    flow = p.get("flow", 0.0)
    body = p.get("flow body", flow)
    stages = p.get("stages", 0.0)
    out = {"start-up": startup, "prefect server": p.get("prefect server", 0.0), "stores": p.get("stores", 0.0),
           "imports": p.get("imports", 0.0), "orchestration": flow - stages, "stages": stages,
           "summary": p.get("summary", 0.0)}
    if "push" in p:  # deploy: the flow is the push and what surrounds it
        out.update({"orchestration": flow - p["push"] - p.get("fetch bundle", 0.0), "stages": 0.0,
                    "fetch bundle": p.get("fetch bundle", 0.0), "push": p["push"]})
    out["exit"] = wall - sum(out.values())
    out["tracking (within the above)"] = p.get("tracking", 0.0)
    out["flow body (within orchestration+stages)"] = body
    return out


def report(label: str, runs: list[tuple[float, dict]], goal: float | None = None) -> None:
    walls = sorted(w for w, _ in runs)
    med = walls[len(walls) // 2]
    g = f" (goal <= {goal:g} s: {'met' if med <= goal else 'not met'})" if goal else ""
    print(f"{label}: median {med:.2f} s over {len(runs)} [{', '.join(f'{w:.2f}' for w, _ in runs)}]{g}")
    parts = [breakdown(w, t) for w, t in runs if t]
    if parts:
        keys = list(parts[0])
        print("    " + ", ".join(f"{k} {sorted(p[k] for p in parts)[len(parts) // 2]:.2f}" for k in keys))
        loaded = runs[-1][1].get("loaded", [])
        print(f"    modules loaded: {', '.join(loaded) or '-'}; torch: {'yes' if 'torch' in loaded else 'no'}")


def ensure_cached(project: Path, env: dict[str, str], label: str) -> None:
    wall, _, out = cli(project, ["run", "transfer", *QUICK], env)
    print(f"{label}: warm-up run {wall:.1f} s")


def deploy_part(project: Path, env: dict[str, str], state: Path, repeat: int, timings: Path) -> None:
    """Register a paper-size policy in the state's store, start an agent, deploy it ``repeat`` times."""
    sys.path.insert(0, str(project))
    os.environ.update({k: v for k, v in env.items() if k.startswith(("TIANGOU_", "MLFLOW_", "PREFECT_HOME"))})
    import tasks  # noqa: F401 - the state's defaults
    from tasks.policy_registry import log_and_register
    from tasks.tracking import tracked_run
    from tiangou.config import load_config
    from tiangou.deploy.bundle import build_bundle
    from tiangou.learn.checkpoint import build_actor
    from tiangou.learn.export import export_policy
    from tiangou.learn.setup import reference_clips
    from tiangou.robots import load_robot
    from tiangou.sim.observations import policy_size

    tmp = Path(tempfile.mkdtemp(prefix="tiangou-bench-policy-"))
    cfg = load_config(overrides=["ppo.actor_hidden_dims=[1024,1024]", "ppo.critic_hidden_dims=[1024,1024]"])
    ex = export_policy(build_actor(cfg.ppo, policy_size(len(cfg.env.ref_horizon)), 12), tmp)
    bundle = build_bundle(tmp / "deploy_bundle.zip", ex.torchscript, reference_clips([], "tiangou"), cfg.env,
                          load_robot("tiangou"), onnx=ex.onnx)
    with tracked_run("tiangou-bench", "paper-size policy") as run:
        reg = log_and_register(run.run_id, ex, "tiangou-policy", "bench-paper", extra_files=[bundle["path"]],
                               tags={"bundle_sha256": bundle["sha256"]})
    print(f"paper-size policy: {bundle['size'] / 1e6:.2f} MB bundle, registered as tiangou-policy v{reg['version']}")
    key = os.urandom(32).hex()
    denv = {**env, "TIANGOU_DEPLOY_KEY": key, "PYTHONPATH": str(project)}
    agent = subprocess.Popen([sys.executable, "-m", "flows.cli", "robot-agent", "--lcm-url", URL, "--seconds", "900",
                              "--state-dir", str(state / "bench-agent")], env=denv, cwd=project,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        line = agent.stdout.readline()  # "robot agent on …": it listens (no fixed wait)
        if "robot agent on" not in line:
            sys.exit(f"robot agent did not start: {line}")
        runs = []
        for _ in range(repeat):
            wall, t, out = cli(project, ["deploy", "--version", str(reg["version"]), "--lcm-url", URL, "--rollback"],
                               denv, timings)
            runs.append((wall, t))
        report("tiangou deploy (paper-size policy, to a running agent)", runs, 3.0)
    finally:
        agent.terminate()
        agent.wait(30)


def stack_part(project: Path, env: dict[str, str], repeat: int, timings: Path, postgres: str) -> None:
    from tasks.services import StackConfig, down, drop_database, postgres_reachable, up

    why = postgres_reachable(postgres)
    if why:
        print(f"service stack: skipped ({why})")
        return

    def free_port() -> int:
        import socket

        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            return s.getsockname()[1]

    tag = uuid.uuid4().hex[:8]
    home = Path(env["TIANGOU_HOME"])
    cfg = StackConfig(postgres=postgres, mlflow_db=f"tiangou_bench_mlflow_{tag}", prefect_db=f"tiangou_bench_prefect_{tag}",
                      mlflow_port=free_port(), prefect_port=free_port(), dask_port=free_port(),
                      dask_dashboard_port=free_port(), home=str(home / f"services-{tag}"), state=str(home))
    os.environ["TIANGOU_HOME"] = str(home)
    t0 = time.perf_counter()
    up(cfg, echo=lambda m: None)
    print(f"service stack up in {time.perf_counter() - t0:.1f} s")
    try:
        senv = {**env, **cfg.env()}
        ensure_cached(project, senv, "quick flow on the stack")  # the store-bound stages (register, evaluate) rerun
        runs = [cli(project, ["run", "transfer", *QUICK], senv, timings)[:2] for _ in range(repeat)]
        report("cached quick flow on the service stack", runs, 5.0)
    finally:
        down(cfg, echo=lambda m: None)
        for db in (cfg.mlflow_db, cfg.prefect_db):
            drop_database(postgres, db)


def inner(args: argparse.Namespace) -> int:
    project = Path(args.project).resolve()
    state = Path(args.state or tempfile.mkdtemp(prefix="tiangou-bench-flow-"))
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PREFECT_", "MLFLOW_", "TIANGOU_"))}
    env["TIANGOU_HOME"] = str(state)
    timings = state / "bench-timings.json"
    print(f"checkout {project}; state in {state}")
    try:
        ensure_cached(project, env, "quick flow")
        runs = [cli(project, ["run", "transfer", *QUICK], env, timings)[:2] for _ in range(args.repeat)]
        report("cached quick flow (embedded default)", runs, 5.0)
        if (project / "flows" / "local_server.py").exists():  # what Prefect's ephemeral server costs per command
            eph = {**env, "TIANGOU_PREFECT_SERVER": "ephemeral"}
            runs = [cli(project, ["run", "transfer", *QUICK], eph, timings)[:2] for _ in range(args.repeat)]
            report("cached quick flow, Prefect's ephemeral server started per command (TIANGOU_PREFECT_SERVER="
                   "ephemeral)", runs)
        runs = [cli(project, ["stage", "evaluate", "--cached", *QUICK], env, timings)[:2] for _ in range(args.repeat)]
        report("tiangou stage evaluate --cached", runs, 3.0)
        runs = [cli(project, ["evaluate", "--alias", "candidate", *QUICK], env, timings)[:2] for _ in range(args.repeat)]
        report("tiangou evaluate --alias candidate (evaluated already: cached)", runs)
        if not args.skip_deploy:
            if args.in_netns:
                deploy_part(project, env, state, args.repeat, timings)
            else:
                print("tiangou deploy: skipped (UDP multicast needs a network namespace: run as root with iproute2)")
    finally:
        subprocess.run([sys.executable, "-m", "flows.cli", "prefect-server", "stop"], env={**env, "PYTHONPATH": str(project)},
                       cwd=project, capture_output=True)
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--state", default=None, help="state folder (default: a new one; a cached one skips the cold run)")
    ap.add_argument("--project", default=str(ROOT), help="the checkout whose CLI runs")
    ap.add_argument("--skip-deploy", action="store_true")
    ap.add_argument("--stack", action="store_true", help="also the cached flow on a service stack of its own")
    ap.add_argument("--stack-only", action="store_true", help="only the service-stack part")
    ap.add_argument("--postgres", default="postgresql://postgres@127.0.0.1:5432")
    ap.add_argument("--in-netns", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.in_netns:
        return inner(args)
    args.state = args.state or tempfile.mkdtemp(prefix="tiangou-bench-flow-")
    args.stack = args.stack or args.stack_only
    ns = None
    if args.stack_only:
        pass
    elif not args.skip_deploy and os.geteuid() == 0 and shutil.which("ip") is not None:
        ns = f"tiangou-bench-{uuid.uuid4().hex[:8]}"
        if subprocess.run(["ip", "netns", "add", ns], capture_output=True).returncode != 0:
            ns = None
    code = 0
    try:
        if args.stack_only:
            pass
        elif ns is None:
            code = inner(args)
        else:  # UDP multicast for the deploy, on the namespace's own loopback
            for cmd in (["ip", "link", "set", "lo", "up"], ["ip", "link", "set", "lo", "multicast", "on"],
                        ["ip", "route", "add", "224.0.0.0/4", "dev", "lo"]):
                subprocess.run(["ip", "netns", "exec", ns, *cmd], check=True)
            code = subprocess.run(["ip", "netns", "exec", ns, sys.executable, __file__, "--in-netns", "--state",
                                   args.state, *[a for a in sys.argv[1:] if a != "--stack"]]).returncode
    finally:
        if ns is not None:
            subprocess.run(["ip", "netns", "delete", ns], capture_output=True)
    if code == 0 and args.stack:  # outside the namespace: PostgreSQL listens on the host's loopback
        project = Path(args.project).resolve()
        env = {k: v for k, v in os.environ.items() if not k.startswith(("PREFECT_", "MLFLOW_", "TIANGOU_"))}
        env["TIANGOU_HOME"] = args.state
        stack_part(project, env, args.repeat, Path(args.state) / "bench-timings.json", args.postgres)
    return code


if __name__ == "__main__":
    sys.exit(main())
