"""``tiangou retarget SOURCE --out CLIP`` and ``tiangou ablation``: CAR retargeting and its ablation."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from flows.commands._common import Overrides, Preset, console, overrides_of

_SHOWN = (("paper_ee_pos_l2_mm", "EE_Pos_L2 [mm]", 1.0), ("paper_ee_pos_l2_raw_mm", "vs Eq.3 [mm]", 1.0),
          ("joint_vel_l2", "JointVel mean [rad/s]", 1.0), ("joint_vel_l2_peak", "JointVel peak [rad/s]", 1.0),
          ("paper_foot_slip_mm", "Foot_Slip [mm/frame]", 1.0), ("paper_foot_slip_cum_mm", "Foot_Slip cum [mm]", 1.0),
          ("foot_slip", "slip, source flags [mm]", 1000.0), ("ms_per_frame", "ms/frame", 1.0))


def print_rows(rows: list[dict]) -> None:
    """Ablation rows (or one retarget result) as a rich table."""
    keys = [k for k in ("reading", "rate_hz") if any(k in r for r in rows)]
    table = Table(*keys, "gait", "variant", *[label for _, label, _ in _SHOWN], "checks")
    for r in rows:
        table.add_row(*[f"{r[k]:g}" if k == "rate_hz" else str(r[k]) for k in keys], str(r["gait"]), str(r["variant"]),
                      *[f"{r[k] * s:.4g}" for k, _, s in _SHOWN], "pass" if r["checks_passed"] else "[red]FAIL[/]")
    console.print(table)


def print_dynamics(checks: dict) -> None:
    """The dynamic checks of one clip: torque / limit per joint kind, frames over, the zero-action hold."""
    if "torque_ratio_p95" not in checks:
        return
    table = Table("joint", "p50", "p95", "max", "gear ratio for p95 at the limit",
                  title=f"Quasi-static torque / limit ({checks['actuator_reading']})")
    for kind in ("abduction", "thigh", "calf"):
        table.add_row(kind, *[f"{checks[f'torque_ratio_{p}_{kind}']:.2f}" for p in ("p50", "p95", "max")],
                      f"{checks[f'transmission_needed_{kind}']:.2f}")
    console.print(table)
    console.print(f"frames over the limit {100 * checks['frames_over_limit']:.1f} %, on two feet or fewer "
                  f"{100 * checks['two_feet_or_fewer']:.1f} %, in flight {100 * checks['flight']:.1f} %")
    if "zero_action_survival_s" in checks:
        c = checks
        console.print(f"zero-action hold: vx {c['zero_action_achieved_vx']:.3f} of {c['zero_action_reference_vx']:.3f} m/s "
                      f"(ratio {c['zero_action_speed_ratio']:.2f}), yaw rate {c['zero_action_achieved_yaw_rate']:.3f} of "
                      f"{c['zero_action_reference_yaw_rate']:.3f} rad/s (ratio {c['zero_action_yaw_ratio']:.2f}), "
                      f"survives {c['zero_action_survival_s']:.2f} s")


def print_reproduction(path: str) -> None:
    """The reproduction table (reproduction.csv) as a rich table: one row per claim of §IV-A."""
    from tiangou.retarget.reproduction import cell_text, read_reproduction, status_text

    repro = read_reproduction(path)
    labels = [c[:-4] for c in repro.columns if c.endswith(" [%]")]
    table = Table("paper's claim", *labels, "status", title="Reproduction of §IV-A")
    for _, r in repro.iterrows():
        table.add_row(str(r["paper"]), *[cell_text(r[f"{lab} [%]"], r[f"{lab} verdict"]) for lab in labels],
                      status_text(r["status"]))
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

        full = load_config(preset, overrides_of(set_))
        cfg = full.retarget
        cfg.components_of(variant)
        src, tgt = load_robot(cfg.source), load_robot(cfg.target)
        clip = load_source(source, src)
        if gait:
            clip = clip.select_gait(gait)
        res = retarget(clip, src, tgt, cfg, variant)
        from tiangou.retarget.dynamics import closed_loop_check

        res.checks.update(closed_loop_check(res.clip, full.env, cfg.dynamics))
        res.clip.save(out)
        print_rows([cell_row(gait or ",".join(clip.gaits), res)])
        print_dynamics(res.checks)
        if res.clip.meta.get("feasibility"):
            f = res.clip.meta["feasibility"]
            console.print(f"feasibility: speed x{f['speed_factor']:.3f}, body raised {f['raise_m']:.3f} m (stance height "
                          f"{f['stance_height_m']:.3f} m), stance duty {f['duty']}, root anchor {f['root_anchor']}")
        from tiangou.retarget.checks import CHECKS

        failed = failed_checks(res.checks)
        kinematic, dynamic = [c for c in failed if c in CHECKS], [c for c in failed if c not in CHECKS]
        console.print(f"{len(res.clip)} frames of {tgt.name} written to {out}"
                      + (f" — [red]failed checks: {', '.join(kinematic)}[/]" if kinematic else " — all physical checks pass"))
        limit = cfg.checks.max_stance_slip_speed
        console.print(f"stance feet slide {res.checks['stance_slip_speed_mps']:.3f} m/s on average ("
                      + (f"limit {limit:g}, retarget.checks.max_stance_slip_speed)" if limit is not None else
                         "no limit set: retarget.checks.max_stance_slip_speed)"))
        if dynamic:
            console.print(f"[yellow]dynamic checks failed: {', '.join(dynamic)}[/] (what the actuators can carry: "
                          "docs/feasibility.md; retarget.feasibility and the preset 'feasible' adapt the motion)")
        elif "torque_within_limits" in res.checks:
            console.print("dynamic checks pass")

    @app.command("ablation")
    def ablation_cmd(
        gaits: Annotated[list[str] | None, typer.Option("--gaits", "-g", help="Gaits (repeatable; default: retarget.ablation.gaits).")] = None,
        variants: Annotated[list[str] | None, typer.Option("--variants", "-v", help="Variants (repeatable; default: all seven).")] = None,
        out: Annotated[Path | None, typer.Option("--out", "-o", help="Folder for the table and figures.")] = None,
        workers: Annotated[int, typer.Option(help="Dask workers for the cells (>1: a local Dask cluster).")] = 1,
        dask_address: Annotated[str | None, typer.Option(help="An existing Dask scheduler, tcp://host:port.")] = None,
        readings: Annotated[list[str] | None, typer.Option("--readings", "-r", help=(
            "Readings of the paper's open equations (repeatable or comma-separated): platform, paper_reading, "
            "paper_printed, or any preset with retarget options; default: retarget.ablation.readings."))] = None,
        rates: Annotated[list[str] | None, typer.Option("--rates", help=(
            "Source rates [Hz] to resample to (repeatable or comma-separated, e.g. 100,60,30); default: "
            "retarget.ablation.rates, else the source's own."))] = None,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Ablation of CAR: readings × rates × gaits × {IK, CAR, CAR−WS, CAR−CC, CAR−HZ, CAR−RS, CAR−JL}; the table,
        the reproduction table of the paper's §IV-A claims and Fig. 3–6 analogues."""
        from flows.ablation import run_ablation
        from tiangou.errors import ConfigError

        def split(values: list[str] | None) -> list[str] | None:
            return [s.strip() for v in values for s in v.split(",") if s.strip()] if values else None

        try:  # their range is checked by the flow
            rate_values = [float(r) for r in split(rates) or []]
        except ValueError:
            raise ConfigError(f"--rates: expected numbers in Hz, got {', '.join(rates or [])}") from None
        result = run_ablation(preset, overrides_of(set_), split(gaits), split(variants), str(out) if out else None,
                              workers=workers, dask_address=dask_address, readings=split(readings), rates=rate_values)
        print_rows(result["rows"])
        rep = result["report"]
        print_reproduction(rep["reproduction"])
        console.print(f"table: {rep['table']}\nsummary: {rep['summary']}\nreproduction: {rep['reproduction_md']}\n"
                      f"figures: {len(rep['figures'])} in {Path(rep['figures'][0]).parent if rep['figures'] else '-'}\n"
                      f"MLflow parent run: {result['parent_run_id']} (experiment {result['experiment']})")
