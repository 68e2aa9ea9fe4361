"""End to end: `tiangou deploy` from the registry → robot agent → simulated Tiangou, under joystick commands.

The policy is the command-following one committed under data/policies/command/ (see its README:
trained by the platform on retargeted Stand, Trot, Backward Trot, Turn Left and Turn Right clips).
Once over memq:// in this process (lockstep, faster than real time), once over real UDP multicast
between separate processes inside a network namespace this test makes (root only).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from tests.deploy.conftest import BUNDLE, KEY, register_bundle

BIN = Path(sys.executable).parent


@pytest.fixture(scope="module")
def registered(tmp_path_factory):
    """The committed policy registered as a new version of tiangou-policy (alias candidate), as `train` does."""
    return register_bundle(BUNDLE.read_bytes(), tmp_path_factory.mktemp("committed"), "tiangou-test-deploy")


def _xy(sim) -> np.ndarray:
    sim.worlds.read_state()
    return sim.worlds.pos[0, :2].copy()


def test_deploy_over_memq_walks_forward_and_backward(registered, monkeypatch):
    from flows.deploy import deploy_in_process
    from tasks.tracking import client
    from tiangou.config import load_config
    from tiangou.deploy.joystick import parse_script
    from tiangou.deploy.lockstep import Lockstep

    monkeypatch.setenv("TIANGOU_DEPLOY_KEY", KEY.hex())
    ls = Lockstep(load_config().deploy, KEY)
    try:
        out = deploy_in_process(ls.lc, ls.pump, alias="candidate")
        assert out["status"] == "accepted" and out["policy_id"] == f"tiangou-policy/{registered['version']}"
        mv = client().get_model_version_by_alias("tiangou-policy", "deployed")
        assert str(mv.version) == str(registered["version"]) and mv.tags["deployed_to"] == "memq://"
        ls.run(2.5)  # start-up ramp, then the policy on the Stand clip
        assert ls.agent.mode == "policy" and not ls.sim.fallen()
        p0 = _xy(ls.sim)
        ls.run(6.0, parse_script("6:forward"))
        p1 = _xy(ls.sim)
        ls.run(4.0, parse_script("4:backward"))
        p2 = _xy(ls.sim)
        assert not ls.sim.fallen(), ls.sim.report()["final_height"]
        assert p1[0] - p0[0] > 0.3, f"6 s of forward command moved the base {p1 - p0} m"
        assert p2[0] - p1[0] < -0.3, f"backward command moved the base {p2 - p1} m"
    finally:
        ls.close()


def test_rejected_deploy_fails_and_keeps_the_alias(registered, monkeypatch):
    """A push to an agent with another key is rejected; the CLI says why and exits 2; nothing moves."""
    from flows.deploy import deploy_in_process
    from tasks.tracking import client
    from tiangou.config import load_config
    from tiangou.deploy.lockstep import Lockstep
    from tiangou.errors import DeployError

    monkeypatch.setenv("TIANGOU_DEPLOY_KEY", bytes(32).hex())
    before = {a for v in client().search_model_versions("name='tiangou-policy'") for a in v.aliases}
    ls = Lockstep(load_config().deploy, KEY)
    try:
        with pytest.raises(DeployError, match="signature does not verify"):
            deploy_in_process(ls.lc, ls.pump, version=registered["version"])
    finally:
        ls.close()
    runs = client().search_runs([client().get_experiment_by_name("tiangou-deploy").experiment_id],
                                order_by=["attributes.start_time DESC"], max_results=1)
    assert runs[0].info.status == "FAILED" and runs[0].data.tags["ack"] == "rejected"
    after = {a for v in client().search_model_versions("name='tiangou-policy'") for a in v.aliases}
    assert before == after


def _namespace_env(tmp_path: Path, **extra: str) -> dict[str, str]:
    """The environment of programs run in the namespace: its 127.0.0.1 is its own, so no Prefect API of this
    process (each program starts its own ephemeral one, in its own PREFECT_HOME); the MLflow store is a file."""
    env = {k: v for k, v in os.environ.items() if k not in ("PREFECT_API_URL", "PREFECT_SERVER_ALLOW_EPHEMERAL_MODE")}
    env.update({"TIANGOU_DEPLOY_KEY": KEY.hex(), "PREFECT_HOME": str(tmp_path / "prefect"), **extra})
    return env


#: the SCHED_FIFO priority of the rig's real-time loops (the simulated robot's 500 Hz, the agent's 50 Hz)
RT_PRIORITY = 10
#: how long the rig's programs may take to start or to finish a step before the test gives up on them: a guard
#: against a hang, not a check (a CLI start-up takes minutes on a 2-core machine busy with trainings)
PATIENCE_S = 900
#: the agent's watchdog in the real-time UDP test [s] (the robot's is deploy.agent.watchdog_s, 0.09): see its docstring
WATCHDOG_S = 0.3


class _Program:
    """A program started in the namespace, its output read as it comes; ``ready`` is set once it printed a
    line starting with ``banner`` (it has started and is in its loop) or ended."""

    def __init__(self, args: list[str], env: dict[str, str], banner: str):
        self.p = subprocess.Popen(args, env={**env, "PYTHONUNBUFFERED": "1"}, stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, text=True)
        self.lines: list[str] = []
        self.ready = threading.Event()
        self._reader = threading.Thread(target=self._read, args=(banner,), daemon=True)
        self._reader.start()

    def _read(self, banner: str) -> None:
        for line in self.p.stdout:
            self.lines.append(line)
            if line.startswith(banner):
                self.ready.set()
        self.ready.set()

    def stop(self) -> str:
        """SIGTERM (`ip netns exec` execs the program: it ends its loop and writes its report); its output."""
        self.p.send_signal(signal.SIGTERM)
        self.p.wait(timeout=60)
        self._reader.join(timeout=10)
        return "".join(self.lines)


def _realtime(pid: int) -> str:
    """Every thread of process ``pid`` on SCHED_FIFO, as a robot runs its bridge and control loop, so the
    machine's other work (a training beside the suite) cannot stall them; "" when done, else why not."""
    try:
        for task in Path(f"/proc/{pid}/task").iterdir():
            os.sched_setscheduler(int(task.name), os.SCHED_FIFO, os.sched_param(RT_PRIORITY))
    except OSError as exc:
        return f"real-time scheduling not available here ({exc}): the loops competed with the machine's load\n"
    return ""


@pytest.mark.slow
def test_deploy_over_udp_multicast_between_processes(registered, netns, tmp_path):
    """Separate processes on real UDP multicast: the simulated robot and the agent in real time, the push, the
    joystick. The two real-time loops run on SCHED_FIFO once started (their start-up and the other programs do
    not), as on a robot, and the agent empties its queue before its watchdog looks.

    The timing of the watchdog is the lockstep tests' (tests/deploy/test_safety.py: damping within 100 ms of the
    last state, one trip recorded, recovery): here the agent's watchdog is ``WATCHDOG_S``, because on a 2-core
    machine running the suite on both cores the simulated robot process itself was once off the CPU for 91 ms
    (over the robot's 90 ms), and the re-ramp that followed ate the backward segment. What this test checks is
    the wire and the loops: the push is accepted, the policy runs, the agent never damps while the joystick
    drives (its report's ``link.damping``), the reversal passes through Stand (its report's ``clips``), and the
    robot walks forward then back without falling. The forward command lasts 2 s (about 1.5 m): in real time the
    committed policy crouched 2.5-4.5 s into a 6 s forward walk in 2 of 4 runs (its README); the lockstep tests and
    the evaluation check the policy."""
    url = "udpm://239.255.76.67:7667?ttl=0"
    env = _namespace_env(tmp_path)

    def start(banner: str, *args: str) -> _Program:
        return _Program(["ip", "netns", "exec", netns, str(BIN / "tiangou"), *args, "--lcm-url", url], env, banner)

    alive = str(3 * PATIENCE_S)  # the loops outlast every step below; SIGTERM ends them
    sim = start("simulated ", "sim-robot", "--seconds", alive, "--report", str(tmp_path / "sim.json"))
    agent = start("robot agent on ", "robot-agent", "--seconds", alive, "--state-dir", str(tmp_path / "agent"),
                  "--report", str(tmp_path / "agent.json"), "--set", f"deploy.agent.watchdog_s={WATCHDOG_S}")
    try:
        notes = ""
        for prog in (sim, agent):
            assert prog.ready.wait(timeout=PATIENCE_S) and prog.p.poll() is None, "".join(prog.lines)
            notes += _realtime(prog.p.pid)
        deploy = subprocess.run(["ip", "netns", "exec", netns, str(BIN / "tiangou"), "deploy", "--version",
                                 str(registered["version"]), "--lcm-url", url], env=env, capture_output=True,
                                text=True, timeout=PATIENCE_S)
        assert deploy.returncode == 0, deploy.stdout + deploy.stderr
        assert "accepted" in deploy.stdout
        joy = subprocess.run(["ip", "netns", "exec", netns, str(BIN / "tiangou"), "joystick", "--script",
                              "2.5:stand,2:forward,5:backward", "--lcm-url", url], env=env, capture_output=True,
                             text=True, timeout=PATIENCE_S)
        assert joy.returncode == 0, joy.stdout + joy.stderr
        joystick_done = time.monotonic()  # the agent's clock too (CLOCK_MONOTONIC is the machine's)
        time.sleep(0.5)
        sim_out, agent_out = notes + sim.stop(), agent.stop()
    finally:
        for prog in (sim, agent):
            if prog.p.poll() is None:
                prog.p.kill()
    report = json.loads((tmp_path / "sim.json").read_text())
    assert report["commands"] > 100 and not report["fallen"], sim_out + agent_out
    x = np.array([s["pos"][0] for s in report["samples"]])
    top = int(np.argmax(x))
    forward, backward = x[top] - x[:top + 1].min(), x[top:].min() - x[top]
    print(f"base: {forward:.2f} m forward, then {backward:.2f} m")
    assert forward > 0.3 and backward < -0.3, (forward, backward, sim_out, agent_out)
    agent_report = json.loads((tmp_path / "agent.json").read_text())
    assert agent_report["policy"] == f"tiangou-policy/{registered['version']}", agent_out
    link, t0 = agent_report["link"], agent_report["started_monotonic_s"]
    print(f"state link: {link['state_messages']} messages, longest gap {link['max_state_gap_s']} s at "
          f"{link['max_state_gap_at_s']} s, longest loop turn {link['max_loop_turn_s']} s at {link['max_loop_turn_at_s']} s,"
          f" joystick done at {joystick_done - t0:.1f} s")
    assert agent_report["modes"].get("policy", 0) > 100, agent_report["modes"]
    # the reversal passed through Stand (deploy.agent.reverse_via_stand_s): the direct switch crouched the robot at
    # 3 of 12 switch times in lockstep, and this test in 3 of 12 runs under load (README "Command switches")
    assert agent_report["clips"][:4] == ["Stand", "Trot", "Stand", "Backward Trot"], agent_report["clips"]
    while_driven = [d for d in link["damping"] if t0 + d["t_s"] < joystick_done]
    assert not while_driven, (while_driven, link, agent_out)


@pytest.mark.slow
def test_transfer_flow_deploy_stage_in_a_namespace(netns, tmp_path):
    """`tiangou run transfer` with transfer.deploy=true ends by pushing its registered policy to an agent."""
    from tests.flows.conftest import tiny_cli_args

    url = "udpm://239.255.76.67:7667?ttl=0"
    env = _namespace_env(tmp_path, TIANGOU_HOME=str(tmp_path / "state"),
                         MLFLOW_TRACKING_URI=f"sqlite:///{tmp_path / 'state' / 'mlflow.db'}")
    agent = subprocess.Popen(["ip", "netns", "exec", netns, str(BIN / "tiangou"), "robot-agent", "--seconds",
                              str(3 * PATIENCE_S),
                              "--lcm-url", url, "--state-dir", str(tmp_path / "agent"), "--report",
                              str(tmp_path / "agent.json")], env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
    try:
        run = subprocess.run(["ip", "netns", "exec", netns, str(BIN / "tiangou"), "run", "transfer", "--preset", "quick",
                              *tiny_cli_args(), "--set", "transfer.deploy=true", "--set", f"deploy.lcm_url={url}"],
                             env=env, capture_output=True, text=True, timeout=600)
        agent.send_signal(signal.SIGTERM)
        agent_out, _ = agent.communicate(timeout=60)
    finally:
        if agent.poll() is None:
            agent.kill()
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert "deploy" in run.stdout and "accepted" in run.stdout, run.stdout[-3000:]
    assert json.loads((tmp_path / "agent.json").read_text())["policy"].startswith("tiangou-policy/"), agent_out


def test_policy_chosen_by_version_alias_or_run(registered):
    from tasks.deploy import resolve_version
    from tiangou.errors import DeployError

    by_alias = resolve_version("tiangou-policy", alias="candidate")
    by_version = resolve_version("tiangou-policy", version=registered["version"])
    run_id = by_version.run_id
    assert resolve_version("tiangou-policy", run_id=run_id).version == by_version.version == by_alias.version
    with pytest.raises(DeployError, match="no version 999"):
        resolve_version("tiangou-policy", version=999)
    with pytest.raises(DeployError, match="exactly one"):
        resolve_version("tiangou-policy", alias="candidate", version=1)
