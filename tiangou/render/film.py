"""Filming: panels of tracks → frames → a video file (and a poster, a GIF), in either simulator's renderer.

:func:`render_video` samples every track at the video's frame times (``settings.fps``), poses the
robots of each panel in that panel's scene (:class:`~tiangou.render.bullet_scene.BulletScene` or
:class:`~tiangou.render.mujoco_scene.MujocoScene`), films them with a
:class:`~tiangou.render.camera.TrackingCamera` that follows the panel's first track, draws the
overlays (:mod:`tiangou.render.overlay`) and sets the panels side by side, left to right. A
track's ghost (the reference) walks beside it, to its left. Frames are encoded as they come (one
frame in memory at a time, plus the GIF's fifth).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tiangou.errors import ConfigError
from tiangou.render.camera import TrackingCamera
from tiangou.render.overlay import caption_of, draw_frame
from tiangou.render.settings import VideoSettings
from tiangou.render.track import Panel, frame_times
from tiangou.render.video import VideoInfo, write_gif, write_poster, write_video

SIMULATORS = ("pybullet", "mujoco")
#: a robot whose base stands this high [m] is filmed from ``distance_m``; others from a distance in proportion
#: (Go1 beside Tiangou fills its panel as Tiangou fills its own)
REFERENCE_HEIGHT_M = 0.5
#: the reference's ghost walks this far [m] (in proportion, as the camera) to the robot's left, beside it
GHOST_SIDE = 0.8


@dataclass(frozen=True)
class Film:
    """A rendered video: ``video`` (its :class:`VideoInfo`), the ``poster`` and ``gif`` paths (or None),
    ``render_s`` and ``encode_s`` wall seconds (rendering and overlays; encoding)."""

    video: VideoInfo
    poster: Path | None
    gif: Path | None
    render_s: float
    encode_s: float


def make_scene(simulator: str, width: int, height: int) -> Any:
    """An empty scene of ``simulator`` (``pybullet`` or ``mujoco``) of the given frame size [px]."""
    if simulator == "pybullet":
        from tiangou.render.bullet_scene import BulletScene

        return BulletScene(width, height)
    if simulator == "mujoco":
        from tiangou.render.mujoco_scene import MujocoScene

        return MujocoScene(width, height)
    raise ConfigError(f"video renderer: expected one of {', '.join(SIMULATORS)}, got {simulator!r}")


def _specs(panels: list[Panel]) -> dict[str, Any]:
    from tiangou.robots.spec import load_robot

    names = {tr.robot for p in panels for tr in p.tracks}
    return {n: load_robot(n) for n in sorted(names)}


def frames(panels: list[Panel], settings: VideoSettings, simulator: str, times: np.ndarray,
           timing: dict[str, float] | None = None) -> Iterator[np.ndarray]:
    """The video's frames (H, W · len(panels), 3) uint8 at ``times`` [s] (module docstring)."""
    if not panels or any(not p.tracks for p in panels):
        raise ConfigError("a video needs at least one panel with at least one track")
    specs = _specs(panels)
    w, h = settings.width, settings.height
    scenes = [make_scene(simulator, w, h) for _ in panels]
    sampled = [[tr.at(times) for tr in p.tracks] for p in panels]
    views, scales = [], []
    for p, tracks in zip(panels, sampled, strict=True):
        lead = tracks[0]
        off = np.asarray(p.offsets[0] if p.offsets else (0.0, 0.0))
        height = float(np.median(lead.pos[:, 2]))
        scales.append(float(np.clip(height / REFERENCE_HEIGHT_M, 0.3, 3.0)))
        cam = TrackingCamera(settings.camera, settings.distance_m * scales[-1], settings.pitch_deg, settings.fov_deg,
                             w, h, target_z=0.8 * height)
        views.append(cam.views(times, lead.pos[:, :2] + off, lead.heading))
    try:
        for k, t in enumerate(times):
            t0 = time.perf_counter()
            row = []
            for pi, (p, tracks, scene) in enumerate(zip(panels, sampled, scenes, strict=True)):
                feet_all, cont_all, markers = [], [], []
                for slot, tr in enumerate(tracks):
                    off = np.array([*(p.offsets[slot] if slot < len(p.offsets) else (0.0, 0.0)), 0.0])
                    spec = specs[tr.robot]
                    if tr.ghost is not None:
                        g, yaw = tr.ghost, float(tr.heading[k])
                        side = GHOST_SIDE * scales[pi] * np.array([-np.sin(yaw), np.cos(yaw), 0.0])
                        scene.pose(specs[g.robot], 100 + slot, g.pos[k] + off + side, g.quat[k], g.q[k], ghost=True)
                    feet_all.append(scene.pose(spec, slot, tr.pos[k] + off, tr.quat[k], tr.q[k]))
                    cont_all.append(tr.contacts[k])
                    if tr.markers is not None:
                        markers.append(tr.markers[k] + off)
                view = views[pi][k]
                img = scene.render(view)
                lead = tracks[0]
                label = " ".join(x for x in (p.title, lead.caption[k] if lead.caption else "") if x)
                cmd = lead.cmd[k] if lead.cmd is not None else None
                img = draw_frame(img, view, lead.pos[k], float(lead.heading[k]), np.concatenate(feet_all),
                                 np.concatenate(cont_all), cmd, np.concatenate(markers) if markers else None,
                                 caption_of(float(t), label, cmd))
                row.append(img)
            if timing is not None:
                timing["render_s"] = timing.get("render_s", 0.0) + time.perf_counter() - t0
            yield row[0] if len(row) == 1 else np.concatenate(row, axis=1)
    finally:
        for s in scenes:
            s.close()


def render_video(panels: list[Panel], settings: VideoSettings, out: str | Path, simulator: str = "pybullet",
                 duration: float | None = None, start: float | None = None, poster: str | Path | None = None,
                 gif: str | Path | None = None) -> Film:
    """Film ``panels`` into ``out`` (``.webm`` or ``.mp4``): ``duration`` [s] from ``start`` (default: the
    first track's length, T samples at dt lasting T·dt); ``poster``: also a PNG of the middle frame; ``gif``: also an animated GIF of every
    fifth frame at half size. Rendering reads the tracks only."""
    if simulator not in SIMULATORS:
        raise ConfigError(f"video renderer: expected one of {', '.join(SIMULATORS)}, got {simulator!r}")
    lead = panels[0].tracks[0] if panels and panels[0].tracks else None
    if lead is None:
        raise ConfigError("a video needs at least one panel with at least one track")
    start = float(lead.t[0]) if start is None else float(start)
    if duration is None:
        step = float(np.median(np.diff(lead.t))) if len(lead.t) > 1 else 1.0 / settings.fps
        duration = float(lead.t[-1] - lead.t[0]) + step  # T samples at dt last T·dt
    if not duration > 0:
        raise ConfigError(f"{out}: video duration must be > 0 s, got {duration}")
    times = frame_times(duration, settings.fps, start)
    timing: dict[str, float] = {}
    mid = len(times) // 2
    keep: dict[str, Any] = {"gif": []}

    def tapped() -> Iterator[np.ndarray]:
        for k, f in enumerate(frames(panels, settings, simulator, times, timing)):
            if k == mid:
                keep["poster"] = f
            if gif is not None and k % 5 == 0:
                keep["gif"].append(f[::2, ::2])
            yield f

    wall0 = time.perf_counter()
    info = write_video(tapped(), out, settings.fps)
    total = time.perf_counter() - wall0
    poster_path = write_poster(keep["poster"], poster) if poster is not None and "poster" in keep else None
    gif_path = write_gif(keep["gif"], gif, settings.fps / 5) if gif is not None else None
    return Film(info, poster_path, gif_path, timing.get("render_s", 0.0), total - timing.get("render_s", 0.0))


@dataclass
class Shot:
    """A video to make: ``name`` (its file stem), a ``title``, the ``panels``, the ``simulator`` that films
    it, and its time span: ``duration`` [s] from ``start`` [s] (the walk's own time)."""

    name: str
    title: str
    panels: list[Panel]
    simulator: str
    start: float
    duration: float


def render_shots(shots: list[Shot], settings: VideoSettings, out_dir: str | Path, fmt: str = "webm") -> dict[str, Film]:
    """Film every shot into ``out_dir/<name>.<fmt>`` with a poster ``<name>.png`` (and ``<name>.gif`` when
    ``settings.gif``); name → :class:`Film`."""
    out = Path(out_dir)
    films = {}
    for s in shots:
        films[s.name] = render_video(s.panels, settings, out / f"{s.name}.{fmt}", s.simulator, s.duration, s.start,
                                     poster=out / f"{s.name}.png", gif=out / f"{s.name}.gif" if settings.gif else None)
    return films
