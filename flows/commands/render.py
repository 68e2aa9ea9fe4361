"""``tiangou render``: film a motion clip file, a registered policy or a bundle on a joystick script."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from flows.commands._common import Overrides, Preset, console, overrides_of
from tiangou.errors import ConfigError


def _size(text: str | None) -> tuple[int | None, int | None]:
    if text is None:
        return None, None
    try:
        w, h = text.lower().split("x")
        return int(w), int(h)
    except ValueError:
        raise ConfigError(f"--size {text!r}: expected WIDTHxHEIGHT in pixels, e.g. 320x180") from None


def register(app: typer.Typer) -> None:
    @app.command("render")
    def render_cmd(
        clip: Annotated[Path | None, typer.Argument(help="A motion file (clip parquet, Go1 log, motion_imitation "
                                                         "JSON) to film; or choose a policy below.")] = None,
        out: Annotated[Path, typer.Option("--out", "-o", help="Video file to write (.webm or .mp4).")] = Path("tiangou.webm"),
        alias: Annotated[str | None, typer.Option("--alias", help="A registered policy by alias.")] = None,
        version: Annotated[int | None, typer.Option("--version", help="A registered policy by version.")] = None,
        run: Annotated[str | None, typer.Option("--run", help="The MLflow run that registered the policy.")] = None,
        bundle: Annotated[Path | None, typer.Option("--bundle", help="A deploy bundle file (no registry).")] = None,
        script: Annotated[str, typer.Option("--script", help="Joystick script the policy walks: SECONDS:ACTION[=STICK],…")]
        = "5:forward,5:backward,5:left,3:stand",
        robot: Annotated[str | None, typer.Option("--robot", help="The robot of a Go1-log-like file (default go1).")] = None,
        simulator: Annotated[str, typer.Option("--simulator", help="pybullet or mujoco: where the policy walks and "
                                                                   "what films it.")] = "pybullet",
        fps: Annotated[float | None, typer.Option("--fps", help="Frames per second (default 15).")] = None,
        size: Annotated[str | None, typer.Option("--size", help="WIDTHxHEIGHT [px] (default 320x180).")] = None,
        camera: Annotated[str | None, typer.Option("--camera", help="side, front, back, iso or chase.")] = None,
        poster: Annotated[bool, typer.Option("--poster", help="Also write a PNG of the middle frame beside it.")] = False,
        gif: Annotated[bool, typer.Option("--gif", help="Also write an animated GIF beside it.")] = False,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Film a clip file as it is, or a policy (--alias/--version/--run or --bundle) walking a joystick script
        through the robot agent, to a video file (feet in contact, the command, a caption drawn on it)."""
        from tiangou.render.walks import film_clip, video_settings

        w, h = _size(size)
        settings = video_settings(fps=fps, width=w, height=h, camera=camera)
        if simulator not in ("pybullet", "mujoco"):
            raise ConfigError(f"--simulator: expected pybullet or mujoco, got {simulator!r}")
        if out.suffix.lower() not in (".webm", ".mp4"):
            raise ConfigError(f"--out {out}: the video file must end in .webm or .mp4")
        poster_path, gif_path = out.with_suffix(".png") if poster else None, out.with_suffix(".gif") if gif else None
        policy = bundle is not None or any(x not in (None, "") for x in (alias, version, run))
        if clip is not None and policy:
            raise ConfigError("film a clip file or a policy, not both")
        if clip is not None:
            if not clip.is_file():
                raise ConfigError(f"{clip}: file not found")
            film = film_clip(clip, settings, out, simulator, robot, poster=poster_path, gif=gif_path)
            what = str(clip)
        elif policy:
            from flows.render import render_policy

            done = render_policy(script, out, settings, bundle, alias, version, run, preset, overrides_of(set_),
                                 simulator, poster=poster_path, gif=gif_path)
            film, what = done["film"], done["policy"]
            if done["fell_at"] is not None:
                console.print(f"[yellow]the robot fell at {done['fell_at']:.2f} s[/]")
        else:
            raise ConfigError("nothing to film: give a clip file, --bundle, or --alias/--version/--run")
        v = film.video
        console.print(f"{what}: {v.frames} frames, {v.width}x{v.height}, {v.duration_s:.1f} s ({v.codec}) → {v.path} "
                      f"(render {film.render_s:.1f} s, encode {film.encode_s:.1f} s)")
        for p in (film.poster, film.gif):
            if p is not None:
                console.print(f"  {p}")
