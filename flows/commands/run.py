"""``tiangou run FLOW`` and ``tiangou stage STAGE``: run the pipeline (or one stage) and summarise it."""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.table import Table

from flows.commands._common import Overrides, Preset, console, overrides_of

FLOWS = ("transfer",)

if TYPE_CHECKING:
    from rich.progress import TaskID


def print_summary(result: dict[str, Any], title: str) -> None:
    """The final table: stages, cached or run, time, key figures, and the MLflow run link."""
    from tasks.tracking import client

    table = Table("stage", "cache", "time [s]", "key figures", title=title)
    for row in result["stages"]:
        figures = "; ".join(f"{k}: {v}" for k, v in row["metrics"].items())
        state = "skipped" if row.get("skipped") else "cached" if row["cached"] else "run"
        table.add_row(row["stage"], state, f"{row['seconds']:.1f}", figures)
    console.print(table)
    info = client().get_run(result["parent_run_id"]).info
    from tasks.tracking import ui_base, ui_link

    where = "" if ui_base() else "`make ui`, then "
    console.print(f"MLflow: experiment {result['experiment']}, parent run {info.run_id} — {where}"
                  f"{ui_link(info.experiment_id, info.run_id)}", highlight=False)


class StageProgress:
    """A rich progress display with one line per stage (spinner while it runs, time when done)."""

    def __init__(self, stages: tuple[str, ...]):
        from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

        self.progress = Progress(SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
                                 console=console, transient=False)
        self.overall = self.progress.add_task("transfer", total=len(stages))
        self.tasks: dict[str, TaskID] = {}

    def __call__(self, stage: str, row: dict[str, Any] | None) -> None:
        if row is None:
            self.tasks[stage] = self.progress.add_task(f"  {stage}", total=1)
            return
        note = "skipped" if row.get("skipped") else "cached" if row["cached"] else f"{row['seconds']:.1f} s"
        self.progress.update(self.tasks[stage], completed=1, description=f"  {stage} [dim]({note})[/]")
        self.progress.advance(self.overall)


def register(app: typer.Typer) -> None:
    @app.command("run")
    def run(
        flow: Annotated[str, typer.Argument(help=f"Flow to run: {', '.join(FLOWS)}.")] = "transfer",
        preset: Preset = "quick",
        set_: Overrides = None,
        refresh: Annotated[list[str] | None, typer.Option("--refresh", help="Rerun this stage even if cached (repeatable); "
                                                         "downstream stages rerun only if its outputs changed.")] = None,
    ) -> None:
        """Run the end-to-end flow on a preset; cached stages are reused, and a summary table is printed."""
        from tiangou.errors import ConfigError

        if flow not in FLOWS:
            raise ConfigError(f"unknown flow {flow!r} (known: {', '.join(FLOWS)})")
        from tasks import timings

        with timings.phase("imports"):
            from flows.transfer import STAGES, transfer_flow

        bar = StageProgress(STAGES)
        with bar.progress, timings.phase("flow"):
            result = transfer_flow(preset, overrides_of(set_), refresh=list(refresh or []), progress=bar)
        with timings.phase("summary"):
            print_summary(result, f"flow {flow} (preset {preset})")

    @app.command("stage")
    def stage(
        name: Annotated[str, typer.Argument(help="Stage to run (robots, source, retarget, ablation, bo, train, ...).")],
        preset: Preset = "quick",
        set_: Overrides = None,
        refresh: Annotated[bool, typer.Option("--refresh/--cached", help="Rerun the stage even if it is cached.")] = True,
    ) -> None:
        """Run one stage alone on the cached results of the stages upstream of it."""
        from tasks import timings

        with timings.phase("imports"):
            from flows.transfer import STAGES, transfer_flow

        bar = StageProgress(STAGES[: STAGES.index(name) + 1] if name in STAGES else STAGES)
        with bar.progress, timings.phase("flow"):
            result = transfer_flow(preset, overrides_of(set_), refresh=[name] if refresh else [], only=name, progress=bar)
        with timings.phase("summary"):
            print_summary(result, f"stage {name} (preset {preset})")
