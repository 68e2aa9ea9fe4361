"""The robot-side commands from the shell: clear errors and exit status 2, no tracebacks."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from tiangou.deploy.joystick import parse_script, segment_at
from tiangou.errors import ConfigError


def _cli(*args: str, **env: str) -> subprocess.CompletedProcess:
    full = {k: v for k, v in os.environ.items() if k != "TIANGOU_DEPLOY_KEY"} | env
    return subprocess.run([sys.executable, "-m", "flows.cli", *args], capture_output=True, text=True, env=full,
                          timeout=120)


def test_keygen_and_an_agent_without_a_key(tmp_path):
    key = tmp_path / "deploy.key"
    made = _cli("keygen", "--out", str(key))
    assert made.returncode == 0 and len(bytes.fromhex(key.read_text().strip())) == 32
    again = _cli("keygen", "--out", str(key))
    assert again.returncode == 2 and "refusing to overwrite" in again.stderr and "Traceback" not in again.stderr
    agent = _cli("robot-agent", "--seconds", "0.1", "--lcm-url", "memq://")
    assert agent.returncode == 2 and "tiangou keygen" in agent.stderr and "Traceback" not in agent.stderr
    ran = _cli("robot-agent", "--seconds", "0.2", "--lcm-url", "memq://", "--key-file", str(key),
               "--state-dir", str(tmp_path / "agent"))
    assert ran.returncode == 0, ran.stderr
    assert "policy: none yet" in ran.stdout


def test_joystick_scripts():
    segs = parse_script("3:forward, 2:left=0.5, 1:stop")
    assert [(s.seconds, s.action, s.stick) for s in segs] == [(3.0, "forward", 1.0), (2.0, "left", 0.5), (1.0, "stop", 1.0)]
    assert segment_at(segs, 3.5).action == "left" and segment_at(segs, 6.5) is None
    msg = segs[1].message()
    assert msg.right_stick[0] == -0.5 and msg.left_stick == [0.0, 0.0]
    assert segs[2].message().left_upper_switch == 1
    for bad, what in (("3forward", "SECONDS:ACTION"), ("2:jump", "one of"), ("0:stand", "seconds > 0"), ("", "empty")):
        with pytest.raises(ConfigError, match=what):
            parse_script(bad)
    bad = _cli("joystick", "--script", "2:jump", "--lcm-url", "memq://")
    assert bad.returncode == 2 and "segment 1" in bad.stderr
