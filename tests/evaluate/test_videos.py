"""Filming a walk does not change it: the trace with a pose recorder equals the trace without one."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tiangou.evaluate.config import CommandSegment


@pytest.mark.parametrize("backend", ["pybullet", "mujoco"])
def test_a_filmed_walk_is_the_walk_without_a_camera(trained_bundle, tiny_cfg, backend):
    from tiangou.evaluate.simulate import run_tiangou
    from tiangou.render.track import PoseRecorder

    segs = [CommandSegment(name="forward", seconds=1.0, vx=0.9), CommandSegment(name="turn", seconds=0.6, yaw_rate=1.0)]
    dep = tiny_cfg.deploy
    plain = run_tiangou(trained_bundle, dep, segs, start_s=2.0, backend=backend)
    poses = PoseRecorder(10.0, "tiangou")
    filmed = run_tiangou(trained_bundle, dep, segs, start_s=2.0, backend=backend, poses=poses)
    pd.testing.assert_frame_equal(plain, filmed)
    track = poses.track()
    assert len(track) == round(3.6 * 10) and np.allclose(np.diff(track.t), 0.1, atol=0.003)
    assert track.t[0] == pytest.approx(-2.0)
    # what was filmed is the walk: the recorder's base positions are the trace's at the same times
    at = plain.set_index("t")
    for t, p in zip(track.t[::6], track.pos[::6], strict=True):
        row = at.iloc[int(np.argmin(np.abs(at.index.to_numpy() - t)))]
        assert abs(row["x"] - p[0]) < 0.03 and abs(row["y"] - p[1]) < 0.03
    assert track.ghost is not None  # the agent's reference, once the policy runs
    assert track.caption[0] == "standing start" and track.caption[-1] == "turn"
    assert np.allclose(track.cmd[-1], [0.0, 1.0])
