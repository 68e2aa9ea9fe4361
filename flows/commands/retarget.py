"""``tiangou retarget SOURCE --out CLIP`` and ``tiangou ablation``: CAR retargeting and its ablation."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from flows.commands._common import Overrides, Preset, console, overrides_of

_SHOWN = (("ee_pos_l2", "EE_Pos_L2 [m]", 1.0), ("ee_pos_l2_raw", "vs Eq.3 [m]", 1.0),
          ("joint_vel_l2", "JointVel mean [rad/s]", 1.0), ("joint_vel_l2_peak", "JointVel peak [rad/s]", 1.0),
          ("foot_slip", "Foot_Slip [mm]", 1000.0), ("ms_per_frame", "ms/frame", 1.0))


def print_rows(rows: list[dict]) -> None:
    """Ablation rows (or one retarget result) as a rich table."""
    table = Table("gait", "variant", *[label for _, label, _ in _SHOWN], "checks")
    for r in rows:
        table.add_row(str(r["gait"]), str(r["variant"]), *[f"{r[k] * s:.4g}" for k, _, s in _SHOWN],
                      "pass" if r["checks_passed"] else "[red]FAIL[/]")
    console.print(table)


def register(app: typer.Typer) -> None:
    @app.command("retarget")
    def retarget_cmd(
        source: Annotated[Path, typer.Argument(
            help="Source motion: a MotionClip .parquet; a Go1 log in the platform's schema (.parquet, .csv) or an "
                 "lcm-logger file (.lcm/.log, see data/README.md); or a motion_imitation .json.")],
        out: Annotated[Path, typer.Option("--out", "-o", help="Where to write the retargeted clip (.parquet).")],
        variant: Annotated[str, typer.Option("--variant", "-v", help="ik, car, or car-ws/cc/hz/rs/jl.")] = "car",
        gait: Annotated[str | None, typer.Option("--gait", "-g", help="Only the frames with this gait label.")] = None,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Retarget a source clip onto the target robot (retarget.source → retarget.target); print metrics and checks."""
        from tiangou.config import load_config
        from tiangou.retarget import retarget
        from tiangou.retarget.ablation import cell_row
        from tiangou.retarget.checks import failed_checks
        from tiangou.retarget.sources import load_source
        from tiangou.robots import load_robot

        cfg = load_config(preset, overrides_of(set_)).retarget
        cfg.components_of(variant)
        src, tgt = load_robot(cfg.source), load_robot(cfg.target)
        clip = load_source(source, src)
        if gait:
            clip = clip.select_gait(gait)
        res = retarget(clip, src, tgt, cfg, variant)
        res.clip.save(out)
        print_rows([cell_row(gait or ",".join(clip.gaits), res)])
        failed = failed_checks(res.checks)
        console.print(f"{len(res.clip)} frames of {tgt.name} written to {out}"
                      + (f" — [red]failed checks: {', '.join(failed)}[/]" if failed else " — all physical checks pass"))

    @app.command("ablation")
    def ablation_cmd(
        gaits: Annotated[list[str] | None, typer.Option("--gaits", "-g", help="Gaits (repeatable; default: retarget.ablation.gaits).")] = None,
        variants: Annotated[list[str] | None, typer.Option("--variants", "-v", help="Variants (repeatable; default: all seven).")] = None,
        out: Annotated[Path | None, typer.Option("--out", "-o", help="Folder for the table and figures.")] = None,
        workers: Annotated[int, typer.Option(help="Dask workers for the cells (>1: a local Dask cluster).")] = 1,
        dask_address: Annotated[str | None, typer.Option(help="An existing Dask scheduler, tcp://host:port.")] = None,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Ablation of CAR: gaits × {IK, CAR, CAR−WS, CAR−CC, CAR−HZ, CAR−RS, CAR−JL}; table and Fig. 3–6 analogues."""
        from flows.ablation import run_ablation

        def split(values: list[str] | None) -> list[str] | None:
            return [s.strip() for v in values for s in v.split(",") if s.strip()] if values else None

        result = run_ablation(preset, overrides_of(set_), split(gaits), split(variants), str(out) if out else None,
                              workers=workers, dask_address=dask_address)
        print_rows(result["rows"])
        rep = result["report"]
        console.print(f"table: {rep['table']}\nsummary: {rep['summary']}\nfigures: {', '.join(rep['figures'])}\n"
                      f"MLflow parent run: {result['parent_run_id']} (experiment {result['experiment']})")
