"""``tiangou compare``: policy architectures trained side by side (paper §IV-B, Figs. 9-10)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from flows.commands._common import Overrides, Preset, console, mlflow_run_link, overrides_of

#: the table's columns the terminal shows (all of them are in comparison.json)
SHOWN = (("variant", "variant", "{}"), ("arch", "arch", "{}"), ("status", "status", "{}"), ("actor_parameters", "actor params", "{:.0f}"),
         ("us_per_env_step", "µs/env step", "{:.0f}"), ("update_us_per_env_step", "update µs/step", "{:.0f}"),
         ("cost_ratio", "cost ×", "{:.2f}"), ("update_cost_ratio", "update ×", "{:.2f}"),
         ("final_return", "final return", "{:.2f}"), ("return_fluctuation", "return fluct.", "{:.2f}"),
         ("final_total_loss", "final loss", "{:.3f}"), ("average_return", "eval return", "{:.2f}"),
         ("survival_rate", "survival", "{:.2f}"))


def register(app: typer.Typer) -> None:
    @app.command("compare")
    def compare(
        archs: Annotated[str | None, typer.Option("--archs", help="Comma-separated variants "
                                                  "(default compare.archs: baseline,bo,ddpm,transformer).")] = None,
        steps: Annotated[int | None, typer.Option("--steps", min=1, help="Env steps per variant "
                                                  "(default compare.total_env_steps, else train.total_env_steps).")] = None,
        clip: Annotated[list[Path] | None, typer.Option("--clip", "-c", help="Reference clip (parquet); repeatable. "
                                                        "Default: train.clips, else a synthetic trot.")] = None,
        refresh: Annotated[bool, typer.Option("--refresh", help="Retrain even where a cached policy exists.")] = False,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Train the baseline MLP, the BO-tuned MLP, a DDPM actor and a Transformer actor-critic on the same
        clips, budget and seeds; log reward and loss curves, wall time per env step and the evaluation as one
        MLflow parent run with a child per architecture, and print the table."""
        from flows.compare import compare_flow
        from tiangou.config import load_config

        overrides = overrides_of(set_)
        names = [a.strip() for a in archs.split(",") if a.strip()] if archs else None
        cfg = load_config(preset, overrides)
        budget = steps or cfg.compare.total_env_steps or cfg.train.total_env_steps
        per_run = max(1, -(-budget // cfg.train.batch_per_iteration))
        runs = len(names or cfg.compare.archs) * len(cfg.compare.seeds)
        columns = (TextColumn("[bold]compare"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[info]}"),
                   TimeElapsedColumn())
        with Progress(*columns, console=console, transient=False) as bar:
            job = bar.add_task("compare", total=per_run * runs, info="")
            done: dict[str, int] = {}

            def on_iteration(label: str, stats) -> None:
                done[label] = stats.iteration + 1
                ret = "-" if stats.mean_return is None else f"{stats.mean_return:.2f}"
                bar.update(job, completed=sum(min(v, per_run) for v in done.values()),
                           info=f"{label}: return {ret}  {stats.steps_per_s:.0f} steps/s")

            out = compare_flow(preset, overrides, names, steps, [str(c) for c in clip or []], refresh, on_iteration)
        rows = out["rows"]
        table = Table("figure", *(r["variant"] for r in rows))
        for key, title, fmt in SHOWN[1:]:
            table.add_row(title, *("-" if r.get(key) is None else fmt.format(r[key]) for r in rows))
        console.print(table)
        console.print(f"{out['env_steps']} env steps per variant; comparison.json, figures and one child run per "
                      f"variant under MLflow parent {mlflow_run_link(out['parent_run_id'])} "
                      f"(experiment {out['experiment']})")
