"""The agent's pass through Stand on a reversal, with the committed command policy in lockstep (PyBullet).

2.16 s into a forward walk is one of the 3 of 12 switch times at which a direct forward-to-backward switch crouched
the robot (README "Command switches", ``bench/bench_switches.py``); through 0.5 s of Stand it walks back."""

from __future__ import annotations

import numpy as np
import pytest

from tests.deploy.conftest import BUNDLE, KEY
from tiangou.config import load_config
from tiangou.deploy.joystick import parse_script
from tiangou.deploy.lockstep import Lockstep


def _forward_then_backward(via_stand_s: float) -> tuple[float, float, list[str]]:
    """(lowest base height after the switch [m], x moved under "backward" [m], the clips the agent played)."""
    ls = Lockstep(load_config(overrides=[f"deploy.agent.reverse_via_stand_s={via_stand_s}"]).deploy, KEY)
    try:
        assert ls.push(BUNDLE.read_bytes()).accepted
        ls.run(2.5)
        played: list[str] = []
        for seg in parse_script("2.16:forward,4:backward"):
            n = int(round(seg.seconds / 0.02))
            for _ in range(n):  # one control period at a time, to see every clip the agent played
                ls.run(0.02, [seg])
                name = ls.agent.player.current.name
                if not played or played[-1] != name:
                    played.append(name)
            if seg.action == "forward":
                n0 = len(ls.sim.samples)
        after = ls.sim.samples[n0:]
        z = [s.pos[2] for s in after]
        assert not ls.sim.fallen()
        return float(min(z)), after[-1].pos[0] - after[0].pos[0], played
    finally:
        ls.close()


@pytest.mark.parametrize("via_stand_s", [0.0, 0.5])
def test_forward_to_backward_through_stand_walks_back_where_the_direct_switch_crouches(via_stand_s):
    low, back, played = _forward_then_backward(via_stand_s)
    if via_stand_s:
        assert played == ["Trot", "Stand", "Backward Trot"], played
        assert low > 0.4 and back < -1.5, (low, back)
    else:
        assert played == ["Trot", "Backward Trot"], played
        assert low < 0.32 and back > -0.5, (low, back)  # crouched and stayed: what the pass is for
    assert np.isfinite(back)
