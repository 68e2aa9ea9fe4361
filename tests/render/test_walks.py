"""What is filmed outside the evaluation: a retargeted clip beside its source, a policy on a joystick script,
and ``tiangou render`` on the command line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_a_retargeted_clip_is_filmed_beside_its_source(go1, tiangou_spec, tmp_path):
    from tiangou.render.video import probe_video
    from tiangou.render.walks import film_retarget, video_settings
    from tiangou.retarget import RetargetConfig, retarget
    from tiangou.retarget.reference_gait import reference_gait

    source = reference_gait(go1, "Trot", seconds=0.6, rate=50.0, vx=0.4)
    res = retarget(source, go1, tiangou_spec, RetargetConfig(), "car")
    film = film_retarget(source, res.clip, video_settings(fps=10, width=96, height=64), tmp_path / "trot.webm",
                         poster=tmp_path / "trot.png")
    got = probe_video(film.video.path)
    assert (got.frames, got.width, got.height) == (round((source.duration + source.dt) * 10), 192, 64)
    assert film.poster.exists()


def test_a_policy_walks_a_joystick_script_on_film(tmp_path):
    from tests.evaluate.conftest import BUNDLE, TINY_EVALUATE
    from tiangou.config import load_config
    from tiangou.errors import ConfigError
    from tiangou.render.video import probe_video
    from tiangou.render.walks import film_policy, script_segments, video_settings

    s = video_settings(fps=5, width=96, height=64, camera="chase")
    tiny_cfg = load_config(overrides=TINY_EVALUATE)
    film, trace = film_policy(BUNDLE.read_bytes(), tiny_cfg.deploy, "1:forward,0.6:left=0.5", s, tmp_path / "w.mp4",
                              start_s=1.0)
    got = probe_video(film.video.path)
    assert got.codec == "h264" and got.frames == round(2.6 * 5) and (got.width, got.height) == (96, 64)
    segs = script_segments("1:forward,0.6:left=0.5", tiny_cfg.deploy.agent.joystick)
    assert segs[1].yaw_rate == pytest.approx(0.5 * tiny_cfg.deploy.agent.joystick.max_yaw_rate)
    assert trace["t"].iloc[-1] > 1.4
    with pytest.raises(ConfigError, match="segment 2: 'stop' damps"):
        script_segments("1:forward,1:stop", tiny_cfg.deploy.agent.joystick)


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "flows.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300, env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})


def test_cli_renders_a_clip_file_and_bad_input_is_a_clear_error(tmp_path):
    out = tmp_path / "log.webm"
    done = _cli("render", str(ROOT / "data" / "sample_go1_log.parquet"), "-o", str(out), "--size", "96x64",
                "--fps", "5", "--poster", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    from tiangou.render.video import probe_video

    assert probe_video(out).width == 96 and out.with_suffix(".png").exists()
    for args, words in ((["--size", "95x64", "--camera", "top", "x.parquet"], "camera: Input should be 'side'"),
                        (["missing.parquet"], "missing.parquet: file not found"),
                        (["--bundle", "nope.zip", "-o", "a.webm"], "nope.zip: bundle file not found")):
        bad = _cli("render", *args, cwd=tmp_path)
        assert bad.returncode == 2 and words in bad.stderr.replace("\n", " ") and "Traceback" not in bad.stderr, (args,
                                                                                                              bad.stderr)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.png", "log.webm"]  # nothing half-written
