"""``tiangou go1 simulate`` (the simulated Go1 under convex MPC writes a Go1 log) and ``tiangou ingest PATH``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from flows.commands._common import Overrides, Preset, console, overrides_of


def print_clip_summary(summary: dict) -> None:
    console.print(f"[bold]{summary['robot']}[/]: {summary['frames']} frames, {summary['duration_s']} s at "
                  f"{summary['fps']} Hz; {', '.join(f'{k}: {v}' for k, v in summary['meta'].items())}", highlight=False)
    table = Table("gait", "seconds", "duty FR FL RR RL", "period [s]", "touchdown phase vs FR (FR FL RR RL)")
    for name, g in summary["gaits"].items():
        table.add_row(name, str(g["seconds"]), " ".join(f"{d:.2f}" for d in g["duty"]), str(g["period"]),
                      " ".join(f"{o:.2f}" for o in g["offsets"]) if g["offsets"] else "—")
    console.print(table)
    check = summary.get("source_check")
    if check:
        heights = " ".join(f"{leg} {h * 1000:+.1f}" for leg, h in check["stance_foot_height_m"].items())
        verdict = "on the ground" if check["source_feet_on_ground"] else f"[red]{check['state'].upper()}[/]"
        console.print(f"source stance-foot height by {check['robot']}'s own FK [mm] ({check['stance_from']}): {heights}"
                      f" — {verdict} (ε {check['eps_m'] * 1000:.0f} mm)", highlight=False)
        for line in check.get("explain", []):
            console.print(f"  could explain it: {line}", highlight=False)


def register(app: typer.Typer) -> None:
    go1 = typer.Typer(help="The simulated Go1 (convex MPC in PyBullet).", no_args_is_help=True)
    app.add_typer(go1, name="go1")

    @go1.command("simulate")
    def simulate(
        out: Annotated[Path, typer.Option("--out", "-o", help="Parquet file to write the Go1 log to.")],
        gaits: Annotated[list[str] | None, typer.Option("--gaits", "-g", help="Gait to run (repeatable; default: gaits.sequence).")] = None,
        seconds: Annotated[float | None, typer.Option("--seconds", help="Seconds per gait (default: each gait's own).")] = None,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Run the gait programme on the simulated Go1 and write its log (with a progress bar)."""
        from rich.progress import Progress

        from tiangou.config import load_config
        from tiangou.go1 import Fell, simulate_go1
        from tiangou.go1.log_file import run_summary, write_go1_log
        from tiangou.motion import log_to_clip
        from tiangou.motion.ingest_summary import clip_summary

        cfg = load_config(preset, overrides_of(set_))
        with Progress(console=console) as bar:
            job = bar.add_task("simulating", total=1.0)
            try:
                df = simulate_go1(gaits or None, seconds, cfg, progress=lambda t, total: bar.update(job, completed=t / total))
            except Fell as exc:
                console.print(f"[red]{exc.args[0]}[/]; the partial log is written")
                df = exc.args[1]
        write_go1_log(df, out)
        s = run_summary(df)
        console.print(f"wrote {out}: {len(df)} rows, {s['sim_s']} s simulated in {s['wall_s']} s (RTF {s['rtf']}), "
                      f"MPC solve p50 {s['mpc_solve_ms_p50']} ms, p99 {s['mpc_solve_ms_p99']} ms", highlight=False)
        print_clip_summary(clip_summary(log_to_clip(df, source=str(out))))

    @app.command("ingest")
    def ingest_cmd(
        path: Annotated[Path, typer.Argument(help="Go1 log (.parquet/.csv), LCM log (.lcm), motion_imitation JSON or MotionClip.")],
        format: Annotated[str | None, typer.Option("--format", "-f", help="clip, parquet, csv, lcm or motion_imitation (default: by suffix).")] = None,
        robot: Annotated[str, typer.Option("--robot", help="Source robot (name or YAML path).")] = "go1",
        fps: Annotated[float | None, typer.Option("--fps", help="Resample to this rate [Hz].")] = None,
        out: Annotated[Path | None, typer.Option("--out", "-o", help="Write the MotionClip here (parquet).")] = None,
        log: Annotated[bool, typer.Option("--log/--no-log", help="Run the cached ingest task (logs to MLflow).")] = False,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Read a motion file, validate it and print a summary (duration, rate, gaits, duty factors, phase offsets)."""
        from tiangou.motion import MotionClip, read_any
        from tiangou.motion.ingest_summary import clip_summary

        if log:
            from prefect import flow

            from tasks.ingest import ingest
            from tasks.tracking import flow_experiment

            @flow(name="ingest")
            def ingest_flow() -> dict:
                return ingest(str(path.resolve()), format, robot, fps, flow_experiment("ingest"))

            result = ingest_flow()
            clip, summary = MotionClip.load(result["clip"]), result["summary"]
        else:
            from tiangou.motion.source_check import source_stance_check
            from tiangou.robots import load_robot

            clip = read_any(path, format, robot=robot, fps=fps)
            summary = clip_summary(clip)
            summary["source_check"] = source_stance_check(clip, load_robot(robot))
        print_clip_summary(summary)
        if out is not None:
            clip.save(out)
            console.print(f"clip written to {out}")
