"""``tiangou robots``: model cards of the robots, URDFs written out, cards logged to MLflow."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from flows.commands._common import Overrides, Preset, console, overrides_of


def print_card(card: dict) -> None:
    """A model card as a rich table."""
    console.rule(f"[bold]{card['name']}[/] — {card['description']}")
    summary = Table(show_header=False, box=None)
    for key, label in (("mass_kg", "mass [kg]"), ("body_leg_ratio", "body/leg ratio (hip distance / (thigh+calf))"),
                       ("leg_length_m", "leg length [m]"), ("standing_height_m", "standing height [m]"),
                       ("kp", "PD Kp [N·m/rad]"), ("kd", "PD Kd [N·m·s/rad]"),
                       ("legged_length_extension_m", "wheels extend length by [m]")):
        if key in card:
            summary.add_row(label, str(card[key]))
    for w in card.get("wheels", []):
        summary.add_row("wheels", w)
    for key, value in card.get("reference_figures", {}).items():
        summary.add_row(f"paper: {key}", str(value))
    if "stand_check" in card:
        sc = card["stand_check"]
        summary.add_row("stand check", f"{sc['seconds']} s under PD, max height deviation {sc['max_height_deviation_m']} m")
    console.print(summary)
    joints = Table("joint", "lower [rad]", "upper [rad]", "torque [N·m]", "default [rad]")
    for j in card["joints"]:
        joints.add_row(j["name"], f"{j['lower']:.3f}", f"{j['upper']:.3f}", f"{j['torque_limit']:.2f}", f"{j['default']:.3f}")
    console.print(joints)


def register(app: typer.Typer) -> None:
    @app.command("robots")
    def robots(
        out: Annotated[Path | None, typer.Option("--out", "-o", help="Folder to copy the URDFs into.")] = None,
        log: Annotated[bool, typer.Option("--log/--no-log", help="Run the robots flow (logs cards and URDFs to MLflow).")] = True,
        workers: Annotated[int, typer.Option(help="Dask workers (>1: a local Dask cluster).")] = 1,
        dask_address: Annotated[str | None, typer.Option(help="An existing Dask scheduler, tcp://host:port.")] = None,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Print a model card per robot (mass, body/leg ratio, standing height, joints, limits) and write the URDFs."""
        if log:
            from flows.robots import robots_flow

            cards = robots_flow(preset, overrides_of(set_), workers=workers, dask_address=dask_address)
        else:
            from tiangou.config import load_config
            from tiangou.robots import load_robot
            from tiangou.robots.model_card import model_card

            cfg = load_config(preset, overrides_of(set_))
            cards = [model_card(load_robot(n)) for n in cfg.robots.cards]
        for card in cards:
            print_card(card)
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            for card in cards:
                shutil.copy(card["urdf"], out / f"{card['name']}.urdf")
            console.print(f"URDFs written to {out}")
