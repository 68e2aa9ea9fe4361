"""``tiangou train``: PPO imitation training with a progress bar, then evaluation and export."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Table

from flows.commands._common import Overrides, Preset, console, overrides_of


def ppo_file_overrides(path: Path) -> list[str]:
    """A whole ``ppo`` YAML (e.g. conf/ppo/paper_optimum.yaml) as ``ppo.key=value`` overrides."""
    import json

    from tiangou.config import read_yaml

    return [f"ppo.{k}={json.dumps(v)}" for k, v in read_yaml(path).items()]


def register(app: typer.Typer) -> None:
    @app.command("train")
    def train(
        clip: Annotated[list[Path] | None, typer.Option("--clip", "-c", help="Reference clip (parquet); repeatable. "
                                                        "Default: train.clips, else a synthetic trot.")] = None,
        ppo_file: Annotated[Path | None, typer.Option("--ppo-file", help="A ppo section YAML, e.g. "
                                                      "conf/ppo/paper_optimum.yaml (Table III).")] = None,
        resume: Annotated[Path | None, typer.Option("--resume", help="Checkpoint to resume from.")] = None,
        export: Annotated[bool, typer.Option("--export/--no-export", help="Export + register the policy.")] = True,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Train a PPO imitation policy (rsl-rl), evaluate it against the untrained one, export it to
        TorchScript and ONNX and register it in MLflow as tiangou-policy."""
        from flows.train import train_flow
        from tiangou.config import load_config
        from tiangou.learn.clip_metrics import per_clip_from_metrics

        overrides = (ppo_file_overrides(ppo_file) if ppo_file else []) + overrides_of(set_)
        total = load_config(preset, overrides).train.iterations
        columns = (TextColumn("[bold]train"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[info]}"),
                   TimeElapsedColumn(), TimeRemainingColumn())
        with Progress(*columns, console=console, transient=False) as bar:
            job = bar.add_task("train", total=total, info="")

            def on_iteration(stats) -> None:
                ret = "-" if stats.mean_return is None else f"{stats.mean_return:.2f}"
                bar.update(job, completed=stats.iteration + 1,
                           info=f"return {ret}  r/step {stats.mean_step_reward:.3f}  {stats.steps_per_s:.0f} steps/s")

            summary = train_flow(preset, overrides, [str(c) for c in clip or []],
                                 str(resume) if resume else None, export, on_iteration)
        table = Table("figure", "value")
        ev = summary["evaluation"]
        table.add_row("average return (trained)", f"{ev['average_return']:.3f}")
        if "evaluation_untrained" in summary:
            table.add_row("average return (untrained)", f"{summary['evaluation_untrained']['average_return']:.3f}")
        if "return_ratio" in summary:
            table.add_row("trained / untrained", f"{summary['return_ratio']:.2f}")
        for key in ("survival_rate", "joint_rmse_rad", "root_position_error_m", "root_orientation_error_rad",
                    "forward_velocity_mps", "reference_forward_velocity_mps"):
            if key in ev:
                table.add_row(key, f"{ev[key]:.4f}")
        tr = summary["train"]
        table.add_row("env steps", str(tr["env_steps"]))
        clips = per_clip_from_metrics(ev)
        table.add_row("training time [s]", f"{tr['seconds']:.1f}")
        table.add_row("checkpoint", tr["checkpoint"])
        if "export" in summary:
            ex = summary["export"]
            table.add_row("registered", f"{ex['registered_name']} v{ex['version']} @{ex['alias']}")
            table.add_row("onnx", ex["onnx"])
        table.add_row("MLflow parent run", summary["parent_run_id"])
        console.print(table)
        if clips:
            per = Table("clip", "return", "survival", "forward [m/s]", "command", "yaw rate [rad/s]", "command",
                        title="per clip (the training evaluation)")
            for name, f in clips.items():
                per.add_row(name, f"{f['return']:.1f}", f"{f['survival']:.2f}", f"{f['forward_mps']:+.3f}",
                            f"{f['command_forward_mps']:+.2f}", f"{f['yaw_radps']:+.3f}", f"{f['command_yaw_radps']:+.2f}")
            console.print(per)
