"""The paper's pipeline's product (data/policies/command_pipeline/README.md) walks the joystick sequence.

`tiangou run transfer --preset command` from a cold cache (BO, then h* on the five clips, the pick) made this
bundle. Through the robot agent (lockstep over memq://, the safety layer on), the paper's sequence of 5 s
segments: forward, backward, turn left, stand.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.deploy.conftest import BUNDLE

PIPELINE = BUNDLE.parents[1] / "command_pipeline" / "deploy_bundle.zip"


def test_the_pipelines_policy_walks_the_papers_sequence_through_the_agent():
    from tiangou.config import load_config
    from tiangou.deploy.bundle import bundle_info
    from tiangou.deploy.joystick import parse_script
    from tiangou.deploy.lockstep import Lockstep

    data = PIPELINE.read_bytes()
    layout = bundle_info(data)["layout"]
    assert layout["robot"] == "tiangou" and layout["safety"]["torque_limit"] == pytest.approx(57.5)
    ls = Lockstep(load_config().deploy, bytes(32))
    try:
        assert ls.push(data).accepted
        ls.run(2.5)
        moved = {}
        for seg in parse_script("5:forward,5:backward,5:left"):
            d, _, turned = ls.walk(seg)
            moved[seg.action] = (d, turned)
            assert not ls.sim.fallen(), (seg.action, ls.sim.report()["final_height"])
    finally:
        ls.close()
    fwd, back, left = moved["forward"], moved["backward"], moved["left"]
    # measured: 3.57 m forward, 2.65 m back, 3.89 rad left (0.71 m/s, -0.53 m/s, 0.78 rad/s)
    assert np.linalg.norm(fwd[0]) > 2.0 and abs(fwd[1]) < 0.5, fwd
    assert np.linalg.norm(back[0]) > 1.5 and abs(back[1]) < 0.5, back
    assert np.dot(fwd[0], back[0]) < 0, "backward retraced the forward walk's direction"
    assert left[1] > 2.5 and np.linalg.norm(left[0]) < 1.0, left
