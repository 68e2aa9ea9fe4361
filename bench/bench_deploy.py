"""Deployment figures over real UDP multicast, inside a network namespace this script makes (root only).

1. **Push time** of a policy of the paper's size (a [1024, 1024] actor, TorchScript + ONNX, with the
   reference clips) from this process to a ``tiangou robot-agent`` process: manifest, chunks, commit,
   until the acknowledgement (median of ``--pushes``).
2. **Control-loop latency** over ``--seconds`` (60 by default): a ``tiangou sim-robot`` process at 500 Hz,
   and the agent in this process running that policy at 50 Hz against it. Per command sent:
   *state → command*, from the arrival of the newest state it used to the command's publication;
   *tick compute*, the tick's own time (observation, policy, safety, publish); the tick period jitter;
   watchdog trips.

    .venv/bin/python bench/bench_deploy.py              # ~90 s
    .venv/bin/python bench/bench_deploy.py --seconds 10 --pushes 1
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

import numpy as np

URL = "udpm://239.255.76.67:7667?ttl=0"
BIN = Path(sys.executable).parent


def outer(args: argparse.Namespace) -> int:
    if os.geteuid() != 0 or shutil.which("ip") is None:
        print("bench_deploy: skipped (network namespaces need root and iproute2)")
        return 0
    ns = f"tiangou-bench-{uuid.uuid4().hex[:8]}"
    if subprocess.run(["ip", "netns", "add", ns], capture_output=True).returncode != 0:
        print("bench_deploy: skipped (cannot make a network namespace here)")
        return 0
    try:
        for cmd in (["ip", "link", "set", "lo", "up"], ["ip", "link", "set", "lo", "multicast", "on"],
                    ["ip", "route", "add", "224.0.0.0/4", "dev", "lo"]):
            subprocess.run(["ip", "netns", "exec", ns, *cmd], check=True)
        return subprocess.run(["ip", "netns", "exec", ns, sys.executable, __file__, "--inner", "--seconds",
                               str(args.seconds), "--pushes", str(args.pushes)]).returncode
    finally:
        subprocess.run(["ip", "netns", "delete", ns], capture_output=True)


def paper_bundle(out: Path) -> tuple[bytes, dict]:
    from tiangou.config import load_config
    from tiangou.deploy.bundle import build_bundle
    from tiangou.learn.checkpoint import build_actor
    from tiangou.learn.export import export_policy
    from tiangou.learn.setup import reference_clips
    from tiangou.robots import load_robot
    from tiangou.sim.observations import policy_size

    cfg = load_config(overrides=["ppo.actor_hidden_dims=[1024,1024]", "ppo.critic_hidden_dims=[1024,1024]"])
    ex = export_policy(build_actor(cfg.ppo, policy_size(len(cfg.env.ref_horizon)), 12), out)
    b = build_bundle(out / "bundle.zip", ex.torchscript, reference_clips([], "tiangou"), cfg.env,
                     load_robot("tiangou"), onnx=ex.onnx)
    return (out / "bundle.zip").read_bytes(), b["layout"]


def pct(x, q) -> float:
    return float(np.percentile(np.asarray(x) * 1000.0, q))


def inner(args: argparse.Namespace) -> int:
    import lcm

    from tiangou.config import load_config
    from tiangou.deploy.agent import RobotAgent
    from tiangou.deploy.push import Pusher, make_manifest

    key = os.urandom(32)
    env = {**os.environ, "TIANGOU_DEPLOY_KEY": key.hex()}
    tmp = Path(tempfile.mkdtemp(prefix="tiangou-bench-deploy-"))
    data, layout = paper_bundle(tmp)
    print(f"bundle: {len(data) / 1e6:.2f} MB ([1024, 1024] actor, TorchScript + ONNX + clips)")

    # 1. push time to an agent process
    agent_p = subprocess.Popen([str(BIN / "tiangou"), "robot-agent", "--lcm-url", URL, "--seconds", "600",
                                "--state-dir", str(tmp / "agent")], env=env, stdout=subprocess.DEVNULL,
                               stderr=subprocess.STDOUT)
    time.sleep(6.0)  # imports
    lc = lcm.LCM(URL)
    cfg = load_config().deploy
    pusher = Pusher(lc, cfg.chunks_per_ms, cfg.ack_timeout_s, cfg.retries)
    times, resent = [], []
    for v in range(1, args.pushes + 1):
        r = pusher.push(make_manifest(data, key, "tiangou-policy", v, "", layout, cfg.chunk_size), data)
        assert r.accepted, r
        times.append(r.seconds)
        resent.append(r.resent_chunks)
    agent_p.terminate()
    agent_p.wait(30)
    print(f"push over UDP multicast: median {np.median(times):.3f} s ({len(data) / np.median(times) / 1e6:.1f} MB/s), "
          f"min {min(times):.3f} s, max {max(times):.3f} s over {len(times)} pushes; chunks resent {resent}")

    # 2. control-loop latency against a simulated robot process
    sim_p = subprocess.Popen([str(BIN / "tiangou"), "sim-robot", "--lcm-url", URL, "--seconds", str(args.seconds + 20)],
                             env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    agent = RobotAgent(lc, cfg, key)
    m = make_manifest(data, key, "tiangou-policy", 1, "", layout, cfg.chunk_size)
    assert agent._load(m, data) is None
    ages, computes, sends, modes = [], [], [], {}
    tick = agent.tick

    def timed_tick(now=None):
        t0 = time.monotonic()
        out = tick(now)
        if out is not None:
            computes.append(time.monotonic() - t0)
        return out

    def on_command(cmd, now):
        last = agent.state.last_arrival()
        t = time.monotonic()
        if last is not None:
            ages.append(t - max(agent.state.t_joint, agent.state.t_base))
        sends.append(t)
        modes[agent.mode] = modes.get(agent.mode, 0) + 1

    agent.tick = timed_tick
    agent.on_command = on_command
    deadline = time.monotonic() + 15
    while not agent.state.complete and time.monotonic() < deadline:
        lc.handle_timeout(10)
    agent.run(args.seconds)
    sim_p.terminate()
    sim_p.wait(30)
    period = np.diff(sends)
    print(f"control loop over {args.seconds:g} s: {len(sends)} commands, modes {json.dumps(modes)}")
    print(f"  state → command: p50 {pct(ages, 50):.2f} ms, p99 {pct(ages, 99):.2f} ms, max {pct(ages, 100):.2f} ms")
    print(f"  tick compute:    p50 {pct(computes, 50):.2f} ms, p99 {pct(computes, 99):.2f} ms")
    print(f"  tick period:     p50 {pct(period, 50):.2f} ms, p99 {pct(period, 99):.2f} ms (target {1000 / 50:.0f} ms)")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--pushes", type=int, default=5)
    ap.add_argument("--inner", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    return inner(args) if args.inner else outer(args)


if __name__ == "__main__":
    sys.exit(main())
