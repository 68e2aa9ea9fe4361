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


def print_load(cards: list[dict]) -> None:
    """The load capacity of the robots side by side: centre of mass, leg shares, and per stance the peak torques,
    the largest ratio to the limit, the weight it carries, the payload with margin and the gear ratio needed."""
    cards = [c for c in cards if "load" in c]
    if not cards:
        return
    head = Table("figure", *[c["name"] for c in cards], title="Load capacity (static, default pose; "
                 + "; ".join(f"{c['name']}: {c['load']['actuator_reading']}" for c in cards) + ")")
    head.add_row("mass [kg]", *[f"{c['load']['mass_kg']:.2f}" for c in cards])
    head.add_row("centre of mass, body frame [m]", *[", ".join(f"{v:+.3f}" for v in c["load"]["com_body_m"]) for c in cards])
    head.add_row("weight on the rear legs", *[f"{100 * c['load']['rear_share']:.1f} %" for c in cards])
    console.print(head)
    for c in cards:
        ld = c["load"]
        table = Table("stance", "balanced", "peak abd/thigh/calf [N·m]", "max |τ|/limit", "carries [kg]",
                      "payload [kg]", f"payload, {100 * ld['margin']:.0f} % margin [kg]", "gear ratio needed",
                      f"… with {ld['payload_test_kg']:g} kg", title=f"{c['name']}: stances")
        for st in ld["stances"]:
            need = "/".join(f"{v:.2f}" for v in st["transmission_needed"].values())
            need_p = "/".join(f"{v:.2f}" for v in st["transmission_needed_with_payload"].values())
            table.add_row(st["stance"], "yes" if st["balanced"] else f"no ({st['tipping_moment_nm']:.0f} N·m)",
                          f"{st['peak_abduction_nm']:.1f}/{st['peak_thigh_nm']:.1f}/{st['peak_calf_nm']:.1f}",
                          f"{st['max_torque_ratio']:.2f}", f"{st['max_weight_kg']:.1f}", f"{st['payload_kg']:.1f}",
                          f"{st['payload_with_margin_kg']:.1f}", need, need_p)
        console.print(table)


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
            cards = [model_card(load_robot(n), cfg.robots.load_margin, cfg.robots.payload_kg) for n in cfg.robots.cards]
        for card in cards:
            print_card(card)
        print_load(cards)
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            for card in cards:
                shutil.copy(card["urdf"], out / f"{card['name']}.urdf")
            console.print(f"URDFs written to {out}")
