"""``tiangou run FLOW``: run a whole flow (today: transfer) and print its summary table."""

from __future__ import annotations

from typing import Annotated

import typer
from rich.table import Table

from flows.commands._common import Overrides, Preset, console, overrides_of

FLOWS = ("transfer",)


def register(app: typer.Typer) -> None:
    @app.command("run")
    def run(
        flow: Annotated[str, typer.Argument(help=f"Flow to run: {', '.join(FLOWS)}.")] = "transfer",
        preset: Preset = "quick",
        set_: Overrides = None,
    ) -> None:
        """Run an end-to-end flow on the chosen preset and print a summary of its stages."""
        from tiangou.errors import ConfigError

        if flow not in FLOWS:
            raise ConfigError(f"unknown flow {flow!r} (known: {', '.join(FLOWS)})")
        from flows.transfer import transfer_flow
        from tasks.tracking import client

        result = transfer_flow(preset, overrides_of(set_))
        table = Table("stage", "time [s]", "key figures", title=f"flow {flow} ({preset})")
        for row in result["stages"]:
            figures = "; ".join(f"{k}: {v}" for k, v in row["metrics"].items())
            table.add_row(row["stage"], f"{row['seconds']:.1f}", figures)
        console.print(table)
        run_info = client().get_run(result["parent_run_id"]).info
        console.print(f"MLflow parent run {run_info.run_id} in experiment {result['experiment']} "
                      f"(`make ui`, then http://127.0.0.1:5000/#/experiments/{run_info.experiment_id}/runs/{run_info.run_id})")
