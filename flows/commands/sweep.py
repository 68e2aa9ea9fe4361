"""``tiangou sweep``: CAR parameters over the grids of conf/sweep.yaml, one comparison table."""

from __future__ import annotations

import typer

from flows.commands._common import Overrides, Preset, console, overrides_of


def register(app: typer.Typer) -> None:
    @app.command("sweep")
    def sweep(preset: Preset = "quick", set_: Overrides = None) -> None:
        """Sweep CAR parameters over the grids of conf/sweep.yaml and log one comparison table."""
        import pandas as pd
        from rich.table import Table

        from flows.sweep import sweep_flow

        result = sweep_flow(preset, overrides_of(set_))
        df = pd.read_csv(result["table"])
        table = Table(*[c for c in ("parameter", "value", "gait", "ee_pos_l2", "joint_vel_l2", "foot_slip") if c in df],
                      title=f"CAR sweep ({result['rows']} cells) — {result['table']}")
        cols = [str(c.header) for c in table.columns]
        for _, row in df.iterrows():
            table.add_row(*[f"{row[c]:.4g}" if isinstance(row[c], float) else str(row[c]) for c in cols])
        console.print(table)
