"""What is filmed besides the evaluation: a clip file, a policy bundle on a joystick script, a retargeted clip.

:func:`film_clip` reads any motion source :func:`tiangou.motion.read_any.read_any` reads (a clip
parquet, a Go1 log, motion_imitation JSON) and films its robot with the clip's own foot positions as
markers and its contact flags. :func:`film_policy` walks the bundle through the robot agent and the
simulated Tiangou (:func:`tiangou.evaluate.simulate.run_tiangou`, lockstep) on a joystick script
(:mod:`tiangou.deploy.joystick` syntax, e.g. ``"3:forward,2:left,2:stand"``) after a standing start,
and films the walk with the agent's reference as its ghost. :func:`film_retarget` sets a retargeted
clip beside its source (the retarget stage's videos).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from pydantic import ValidationError

from tiangou.errors import ConfigError
from tiangou.render.film import Film, render_video
from tiangou.render.settings import VideoSettings
from tiangou.render.track import Panel, PoseRecorder, clip_track

if TYPE_CHECKING:
    import pandas as pd

    from tiangou.deploy.config import DeployConfig, JoystickConfig
    from tiangou.evaluate.config import CommandSegment
    from tiangou.motion.clip import MotionClip


def video_settings(**values: Any) -> VideoSettings:
    """:class:`VideoSettings` from keyword values, a :class:`ConfigError` naming each bad one."""
    try:
        return VideoSettings(**{k: v for k, v in values.items() if v is not None})
    except ValidationError as exc:
        bad = "; ".join(f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']} (got {e.get('input')!r})" for e in exc.errors())
        raise ConfigError(f"video settings: {bad}") from None


def script_segments(script: str, joystick: JoystickConfig) -> list[CommandSegment]:
    """A joystick script as the evaluation's command segments, the sticks scaled as the agent scales them
    (``deploy.agent.joystick``)."""
    from tiangou.deploy.joystick import parse_script
    from tiangou.evaluate.config import CommandSegment

    out = []
    for n, seg in enumerate(parse_script(script)):
        if seg.action == "stop":
            raise ConfigError(f"joystick script segment {n + 1}: 'stop' damps the robot; a walk to film has "
                              "forward, backward, left, right and stand")
        vx = {"forward": joystick.max_forward, "backward": -joystick.max_backward}.get(seg.action, 0.0) * seg.stick
        yaw = {"left": joystick.max_yaw_rate, "right": -joystick.max_yaw_rate}.get(seg.action, 0.0) * seg.stick
        out.append(CommandSegment(name=f"{n + 1}:{seg.action}", seconds=seg.seconds, vx=vx, yaw_rate=yaw))
    return out


def film_clip(path: str | Path, settings: VideoSettings, out: str | Path, simulator: str = "pybullet",
              robot: str | None = None, poster: str | Path | None = None, gif: str | Path | None = None) -> Film:
    """Film the motion in ``path`` (its robot: the clip's, or ``robot`` for a log) into ``out``."""
    from tiangou.motion.read_any import read_any

    clip = read_any(path, robot=robot or "go1")
    if robot and clip.robot != robot:
        raise ConfigError(f"{path}: the clip is of {clip.robot!r}, not {robot!r}")
    return render_video([Panel([clip_track(clip)], clip.robot)], settings, out, simulator, poster=poster, gif=gif)


def film_policy(bundle: bytes, deploy_cfg: DeployConfig, script: str, settings: VideoSettings, out: str | Path,
                backend: str = "pybullet", start_s: float = 2.0, poster: str | Path | None = None,
                gif: str | Path | None = None) -> tuple[Film, pd.DataFrame]:
    """Walk ``bundle`` on ``script`` (module docstring) in ``backend`` and film it with that simulator's
    renderer (``settings.renderer`` other than auto picks another); the film and the walk's trace."""
    from tiangou.evaluate.simulate import run_tiangou

    segments = script_segments(script, deploy_cfg.agent.joystick)
    poses = PoseRecorder(settings.fps, deploy_cfg.agent.robot)
    trace = run_tiangou(bundle, deploy_cfg, segments, start_s=start_s, backend=backend, poses=poses)
    seconds = start_s + sum(s.seconds for s in segments)
    sim = backend if settings.renderer == "auto" else settings.renderer
    film = render_video([Panel([poses.track()], "Tiangou")], settings, out, sim, duration=seconds, start=-start_s,
                        poster=poster, gif=gif)
    return film, trace


def film_retarget(source: MotionClip, target: MotionClip, settings: VideoSettings, out: str | Path, simulator: str = "pybullet",
                  poster: str | Path | None = None) -> Film:
    """A retargeted clip beside its source (paper Fig. 2 in motion): the source robot (Go1) left, the target
    (Tiangou) right, on the same time base, each with its clip's foot positions as markers and its contact
    flags on the feet, so slip and penetration show."""
    if abs(source.duration - target.duration) > 0.1 + 2 * max(source.dt, target.dt):
        raise ConfigError(f"the retargeted clip ({target.duration:.2f} s) and its source ({source.duration:.2f} s) "
                          "do not share a time base")
    panels = [Panel([clip_track(source, "source: ")], source.robot), Panel([clip_track(target, "retargeted: ")], target.robot)]
    sim = simulator if settings.renderer == "auto" else settings.renderer
    return render_video(panels, settings, out, sim, poster=poster)
