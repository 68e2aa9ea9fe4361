"""``tiangou env``: build the imitation environment from the config and take a quick look at it."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from flows.commands._common import Overrides, Preset, console, overrides_of


def register(app: typer.Typer) -> None:
    @app.command("env")
    def env(
        clip: Annotated[list[Path] | None, typer.Option("--clip", "-c", help="Tiangou clip (parquet); repeatable. "
                                                        "Default: the synthetic test trot.")] = None,
        variant: Annotated[str, typer.Option(help="single, multi or payload (see tiangou.sim.registration).")] = "single",
        steps: Annotated[int, typer.Option(help="Control steps to roll out with zero actions.")] = 200,
        seed: Annotated[int, typer.Option(help="Seed of the rollout.")] = 0,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Roll out zero actions (hold the reference under PD) and print the Eq. 13 terms and episode endings."""
        from tiangou.sim.registration import make_env
        from tiangou.sim.rollout import zero_action_rollout

        environment = make_env(variant, clip_paths=clip or None, preset=preset, overrides=overrides_of(set_), seed=seed)
        b = environment.batch
        console.print(f"{variant} on {b.worlds.backend}: {b.table.num_clips} clip(s), policy obs {b.policy_dim}, critic obs {b.critic_dim}, "
                      f"{environment.cfg.substeps} × {environment.cfg.sim_dt * 1e3:.0f} ms physics per action, "
                      f"base mass {b.worlds.base_mass[0]:.1f} kg")
        summary = zero_action_rollout(environment, steps, seed)
        environment.close()
        table = Table("quantity", "value")
        table.add_row("mean reward per step (Eq. 13)", f"{summary.mean_reward:.3f}")
        for name, value in summary.mean_terms.items():
            table.add_row(f"  kernel {name}", f"{value:.3f}")
        table.add_row("episodes ended", str(len(summary.episode_lengths)))
        if summary.episode_lengths:
            mean_length = sum(summary.episode_lengths) / len(summary.episode_lengths)
            table.add_row("mean episode length (control steps)", f"{mean_length:.1f}")
        for name, count in summary.endings.items():
            table.add_row(f"  ended by {name}", str(count))
        console.print(table)
