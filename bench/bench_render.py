"""Rendering cost: seconds per frame and per second of video, for each simulator's renderer and frame size.

The poses are a real walk: the committed command policy through the agent for ``--seconds`` of forward,
turn and stand (recorded once at 15 fps, ~20 s of simulation), then filmed with the evaluation's
overlays and encoded to WebM/VP9. Per simulator and size it prints the render (frame + overlays) and
encode seconds per frame and the wall seconds per second of video; then the issue's goal, a 20 s walk
at 15 fps at the evaluation's default size (one panel), filmed whole.

    .venv/bin/python bench/bench_render.py                       # both simulators, 160x96 / 320x180 / 640x360
    .venv/bin/python bench/bench_render.py --sizes 320x180 --frames 60 --simulators mujoco
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from tiangou.config import load_config
from tiangou.evaluate.config import CommandSegment
from tiangou.evaluate.simulate import run_tiangou
from tiangou.paths import data_dir
from tiangou.render.film import render_video
from tiangou.render.settings import VideoSettings
from tiangou.render.track import Panel, PoseRecorder


def record_walk(seconds: float, fps: float) -> object:
    cfg = load_config()
    bundle = (data_dir() / "policies" / "command" / "deploy_bundle.zip").read_bytes()
    third = seconds / 3
    segs = [CommandSegment(name="forward", seconds=third, vx=0.9), CommandSegment(name="turn", seconds=third, yaw_rate=1.0),
            CommandSegment(name="stand", seconds=seconds - 2 * third - 2.0)]
    poses = PoseRecorder(fps, "tiangou")
    t0 = time.perf_counter()
    run_tiangou(bundle, cfg.deploy, segs, start_s=2.0, poses=poses)
    print(f"recorded a {seconds:g} s walk of the committed policy at {fps:g} fps in {time.perf_counter() - t0:.1f} s "
          "(simulation, not counted below)")
    return poses.track()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--simulators", nargs="+", default=["pybullet", "mujoco"])
    ap.add_argument("--sizes", nargs="+", default=["160x96", "320x180", "640x360"])
    ap.add_argument("--frames", type=int, default=45, help="Frames filmed per simulator and size.")
    ap.add_argument("--fps", type=float, default=15.0)
    ap.add_argument("--seconds", type=float, default=20.0, help="Length of the goal's walk [s].")
    args = ap.parse_args()
    track = record_walk(args.seconds, args.fps)
    tmp = Path(tempfile.mkdtemp(prefix="tiangou-bench-render-"))
    print(f"\n{'simulator':<10} {'size':>8} {'frames':>6} {'render s/frame':>15} {'encode s/frame':>15} "
          f"{'wall s/frame':>13} {'s per s of video':>17}")
    for sim in args.simulators:
        for size in args.sizes:
            w, h = (int(v) for v in size.split("x"))
            s = VideoSettings(fps=args.fps, width=w, height=h)
            t0 = time.perf_counter()
            film = render_video([Panel([track], "Tiangou")], s, tmp / f"{sim}_{size}.webm", sim,
                                duration=args.frames / args.fps, start=float(track.t[0]) + 2.0)
            wall = time.perf_counter() - t0
            n = film.video.frames
            print(f"{sim:<10} {size:>8} {n:>6} {film.render_s / n:>15.4f} {film.encode_s / n:>15.4f} {wall / n:>13.4f} "
                  f"{wall / film.video.duration_s:>17.3f}")
    print(f"\ngoal: a {args.seconds:g} s walk at {args.fps:g} fps in at most 60 s (one 320x180 panel, as the evaluation)")
    s = VideoSettings(fps=args.fps, width=320, height=180)
    for sim in args.simulators:
        t0 = time.perf_counter()
        film = render_video([Panel([track], "Tiangou")], s, tmp / f"goal_{sim}.webm", sim)
        wall = time.perf_counter() - t0
        print(f"  {sim:<10} {film.video.frames} frames, {film.video.duration_s:.1f} s of video in {wall:.1f} s "
              f"({'met' if wall <= 60 else 'missed'}; {Path(film.video.path).stat().st_size / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
