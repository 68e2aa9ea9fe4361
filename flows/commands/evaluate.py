"""``tiangou evaluate``: a registered policy on the paper's tests in simulation, and the champion chosen."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from flows.commands._common import Overrides, Preset, console, mlflow_run_link, overrides_of


def _fmt(v) -> str:
    if isinstance(v, float):
        return "—" if v != v else f"{v:.3g}"
    return "" if v is None else str(v)


def register(app: typer.Typer) -> None:
    @app.command("evaluate")
    def evaluate_cmd(
        alias: Annotated[str | None, typer.Option("--alias", help="Registry alias (default: candidate).")] = None,
        version: Annotated[int | None, typer.Option("--version", help="Registry version number.")] = None,
        run: Annotated[str | None, typer.Option("--run", help="The MLflow run that registered the policy.")] = None,
        report: Annotated[Path | None, typer.Option("--report", help="Also write the HTML report here.")] = None,
        lcm: Annotated[bool, typer.Option("--lcm", help="Through the agent and the simulated robot over the deploy "
                                                        "section's lcm_url, in real time (default: lockstep over memq://).")] = False,
        backend: Annotated[str | None, typer.Option("--backend", help="The simulator of the walks: pybullet (default) or "
                                                                      "mujoco; the sequence is also walked in the other "
                                                                      "(evaluate.cross_check) and set beside it.")] = None,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Walk a registered policy through the paper's tests in simulation (joystick sequence beside Go1, FR-hip,
        body, speed with and without 40 kg, loading mid-walk, pushes, friction, mass) through the robot agent;
        log tables, figures and an HTML report to MLflow; move 'champion' to it when it beats the champion."""
        from tasks import timings

        with timings.phase("imports"):
            from flows.evaluate import evaluate_flow

        overrides = (overrides_of(set_) + (["evaluate.transport=lcm"] if lcm else [])
                     + ([f"evaluate.backend={backend}"] if backend else []))
        with timings.phase("flow"):
            out = evaluate_flow(preset, overrides, alias, version, run, str(report) if report else None)
        t = Table("measure", "unit", "measured", "paper", "goal", "verdict", title=f"{out['name']} {out['comparison']['candidate']}")
        for r in out["candidate"]["summary"]:
            style = {"pass": "green", "fail": "red"}.get(r["verdict"])
            t.add_row(r["measure"], r["unit"], _fmt(r["measured"]), r["paper"], r["goal"],
                      f"[{style}]{r['verdict']}[/]" if style else r["verdict"])
        console.print(t)
        cmp = out["comparison"]
        console.print(f"champion: {cmp['decision']} ({cmp['reason']}); champion is {cmp['champion_after']}")
        from tasks.tracking import client

        exp = client().get_run(out["candidate"]["mlflow_run_id"]).info.experiment_id
        console.print(f"evaluation run: {mlflow_run_link(out['candidate']['mlflow_run_id'], exp)}")
        if report:
            console.print(f"report: {report}")
