"""Videos of tracks in both simulators: frame count and size, what the floor grid shows, posters and GIFs."""

from __future__ import annotations

import numpy as np
import pytest

from tests.render.conftest import SIMULATORS, require, standing_track


@pytest.mark.parametrize("simulator", SIMULATORS)
def test_a_short_clip_renders_to_a_video_of_the_expected_frames_and_size(simulator, tmp_path):
    from tiangou.motion.read_any import read_any
    from tiangou.render.film import render_video
    from tiangou.render.settings import VideoSettings
    from tiangou.render.track import Panel, clip_track
    from tiangou.render.video import probe_video

    require(simulator)
    clip = read_any("data/sample_go1_log.parquet")
    track = clip_track(clip)
    settings = VideoSettings(fps=10, width=96, height=64)
    film = render_video([Panel([track], "Go1"), Panel([standing_track()], "Tiangou")], settings,
                        tmp_path / "clip.webm", simulator, duration=1.2, poster=tmp_path / "clip.png",
                        gif=tmp_path / "clip.gif")
    got = probe_video(tmp_path / "clip.webm")
    assert (got.frames, got.width, got.height) == (12, 192, 64)  # two panels side by side
    assert got.codec == "vp9" and abs(got.duration_s - 1.2) < 0.05
    assert film.video.frames == 12 and film.render_s > 0
    from PIL import Image

    assert Image.open(tmp_path / "clip.png").size == (192, 64)
    gif = Image.open(tmp_path / "clip.gif")
    assert gif.n_frames == 3 and gif.size == (96, 32)  # every fifth frame at half size


@pytest.mark.parametrize("simulator", SIMULATORS)
def test_a_robot_that_walked_1m_is_filmed_on_a_moved_floor(simulator):
    """The tracking camera keeps the robot in place; the grid under it moves: a standing frame and one after
    1 m differ, where two standing frames are the same picture."""
    from tiangou.render.film import frames
    from tiangou.render.settings import VideoSettings
    from tiangou.render.track import Panel, Track

    require(simulator)
    still = standing_track(seconds=1.0)
    moved = standing_track(seconds=1.0)
    moved = Track(moved.robot, moved.t, moved.pos + [1.0, 0.0, 0.0], moved.quat, moved.q, moved.contacts, moved.cmd,
                  moved.caption)
    s = VideoSettings(fps=1, width=160, height=96, camera="side")
    times = np.array([0.0])
    a, b, c = (next(iter(frames([Panel([tr])], s, simulator, times))) for tr in (still, still, moved))
    assert a.shape == (96, 160, 3)
    assert np.array_equal(a, b)
    diff = np.abs(a.astype(int) - c.astype(int)).sum(axis=2) > 30
    assert diff.mean() > 0.05, f"only {diff.mean():.1%} of the pixels changed"
    # the robot stays where the camera keeps it: its middle rows change far less than the floor's bottom rows
    assert diff[-15:].mean() > diff[40:60, 60:100].mean()


def test_the_two_renderers_frame_the_robot_alike():
    """Same camera model: the robot's silhouette (non-floor pixels around the image centre) overlaps."""
    from tiangou.render.film import frames
    from tiangou.render.settings import VideoSettings
    from tiangou.render.track import Panel

    require("mujoco")
    s = VideoSettings(fps=1, width=160, height=96, camera="side")
    imgs = [next(iter(frames([Panel([standing_track()])], s, sim, np.array([0.0])))) for sim in SIMULATORS]
    centre = [img[20:80, 40:120].astype(int) for img in imgs]
    dark = [(c.sum(axis=2) < 420) | (np.ptp(c, axis=2) > 60) for c in centre]  # not the pale grey/blue floor
    overlap = (dark[0] & dark[1]).sum() / max(1, (dark[0] | dark[1]).sum())
    assert overlap > 0.3, overlap
