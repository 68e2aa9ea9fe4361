"""Bad video settings are clear errors naming the setting and what was expected."""

from __future__ import annotations

import numpy as np
import pytest

from tests.render.conftest import standing_track


@pytest.mark.parametrize("override, words", [
    ("evaluate.video.width=321", ["evaluate.video.width", "even"]),
    ("evaluate.video.height=10", ["evaluate.video.height", "48"]),
    ("evaluate.video.fps=0", ["evaluate.video.fps", "greater than 0"]),
    ("evaluate.video.fps=240", ["evaluate.video.fps", "60"]),
    ("evaluate.video.camera=top", ["evaluate.video.camera", "side", "chase"]),
    ("evaluate.video.renderer=blender", ["evaluate.video.renderer", "pybullet", "mujoco"]),
    ("evaluate.video.walks=[sequence, dance]", ["evaluate.video.walks", "push"]),
])
def test_a_bad_setting_is_a_config_error_naming_it(override, words):
    from tiangou.config import load_config
    from tiangou.errors import ConfigError

    with pytest.raises(ConfigError) as exc:
        load_config(overrides=[override])
    msg = str(exc.value)
    assert all(w in msg for w in words), msg


def test_library_calls_reject_unknown_cameras_renderers_and_formats(tmp_path):
    from tiangou.errors import ConfigError
    from tiangou.render.camera import TrackingCamera
    from tiangou.render.film import render_video
    from tiangou.render.settings import VideoSettings
    from tiangou.render.track import Panel
    from tiangou.render.video import write_video

    with pytest.raises(ConfigError, match="camera 'top': expected one of side, front"):
        TrackingCamera("top", 2.0, -20, 45, 64, 48)
    with pytest.raises(ConfigError, match="renderer: expected one of pybullet, mujoco, got 'blender'"):
        render_video([Panel([standing_track()])], VideoSettings(width=64, height=48), tmp_path / "a.webm", "blender")
    with pytest.raises(ConfigError, match="format must be one of webm, mp4, got 'avi'"):
        write_video([np.zeros((48, 64, 3), np.uint8)], tmp_path / "a.avi", 10)
    with pytest.raises(ConfigError, match="must be even"):
        write_video([np.zeros((47, 64, 3), np.uint8)], tmp_path / "b.webm", 10)
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_mp4_is_h264_and_plays_its_frames(tmp_path):
    from tiangou.render.video import probe_video, write_video

    frames = [np.full((48, 64, 3), 20 * k, np.uint8) for k in range(6)]
    info = write_video(frames, tmp_path / "a.mp4", 12)
    got = probe_video(info.path)
    assert got.codec == "h264" and (got.frames, got.width, got.height) == (6, 64, 48)
    assert abs(got.duration_s - 0.5) < 0.05
