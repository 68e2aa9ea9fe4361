"""Options every command shares (--preset, --set) and small output helpers."""

from __future__ import annotations

from typing import Annotated

import typer
from rich.console import Console

console = Console()

Preset = Annotated[str | None, typer.Option("--preset", "-p", help="Preset from conf/presets/ (quick, paper, command, ...); a+b merges preset b over a.")]
Overrides = Annotated[
    list[str] | None,
    typer.Option("--set", "-s", help="Override a config value: section.key=value (repeatable; value parsed as YAML)."),
]


def overrides_of(values: list[str] | None) -> list[str]:
    return list(values or [])


def mlflow_run_link(run_id: str, experiment_id: str | None = None) -> str:
    """Where to find a run in the MLflow UI (``make ui`` serves it on 127.0.0.1:5000)."""
    if experiment_id:
        from tasks.tracking import ui_link

        return ui_link(experiment_id, run_id)
    return f"run {run_id}"
