"""``tiangou bo``: Bayesian optimisation of PPO (GP + Thompson sampling over the 64,512 configurations)."""

from __future__ import annotations

import json
from typing import Annotated

import typer
from rich.table import Table

from flows.commands._common import Overrides, Preset, console, overrides_of


def bo_overrides(trials: int | None, mode: str | None, workers: int | None, dask_address: str | None,
                 objective: str | None, fresh: bool) -> list[str]:
    """The command's options as ``bo.*`` overrides (so they are part of the logged config)."""
    out = []
    for key, value in (("trials", trials), ("mode", mode), ("workers", workers), ("dask_address", dask_address),
                       ("objective", objective)):
        if value is not None:
            out.append(f"bo.{key}={json.dumps(value)}")
    if fresh:
        out.append("bo.resume=false")
    return out


def print_summary(summary: dict) -> None:
    console.rule("[bold]Bayesian optimisation")
    console.print(f"trials: {summary['trials']} ({summary['complete']} complete, {summary['failed']} failed)   "
                  f"study: {summary['study_path']}")
    if "best" in summary:
        table = Table("h* (highest posterior mean)", "value")
        for k, v in summary["best"].items():
            table.add_row(k, str(v))
        table.add_row("posterior mean ± sd", f"{summary['best_posterior_mean']:.4f} ± {summary['best_posterior_sd']:.4f}")
        table.add_row("best observed", f"{summary['best_observed']:.4f}")
        console.print(table)
    console.print(f"MLflow: experiment {summary['experiment']}, parent run {summary['parent_run_id']} "
                  "(figures/fig7_convergence.png, figures/fig8_sampling_heatmap.png, tables/posterior_table.csv)")


def register(app: typer.Typer) -> None:
    @app.command("bo")
    def bo(
        trials: Annotated[int | None, typer.Option("--trials", "-n", help="Trials in all (default bo.trials = 40).")] = None,
        mode: Annotated[str | None, typer.Option("--mode", help="full (all 64,512) or hierarchical (paper).")] = None,
        workers: Annotated[int | None, typer.Option("--workers", "-w", help="Parallel trials; >1 = Dask LocalCluster.")] = None,
        dask_address: Annotated[str | None, typer.Option("--dask-address", help="tcp://host:port of a Dask scheduler.")] = None,
        objective: Annotated[str | None, typer.Option("--objective", help="train (PPO) or synthetic (test function).")] = None,
        fresh: Annotated[bool, typer.Option("--fresh", help="Start a new study instead of resuming.")] = False,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Tune network architecture and PPO hyperparameters: each trial trains and evaluates a policy;
        a GP over the whole grid picks the next (exact Thompson sampling, by default in a trust region around the best so far; bo.gp.acquisition). Rerunning the same command resumes the study."""
        from flows.bo import run_bo

        summary = run_bo(preset, bo_overrides(trials, mode, workers, dask_address, objective, fresh)
                         + overrides_of(set_))
        print_summary(summary)
