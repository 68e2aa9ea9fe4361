"""Flow ``ablation``: gaits × variants of retargeting (paper §IV-A, Fig. 3–6).

source (Go1 under MPC, or a clip file) → one cached ``retarget-cell`` task per (reading, rate, gait,
variant) → the table (parquet, CSV), its summary, the reproduction table of §IV-A's claims
(:mod:`tiangou.retarget.reproduction`) and the figures as artifacts of the parent run.

Runs: the flow's parent run → the source stage's run and the ``retarget`` stage's run → one run
per cell under the latter. The per-variant summary is the parent run's description, the table of
cells the stage run's.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from prefect import flow

from flows.sections import run_of
from tasks.go1 import go1_source
from tasks.retarget import ablation_report, retarget_cell, robot_files
from tasks.tracking import flow_experiment, markdown_table, stage_run, tracked_run
from tiangou.config import Config, load_config
from tiangou.errors import ConfigError
from tiangou.paths import state_dir
from tiangou.retarget.config import RetargetConfig
from tiangou.retarget.readings import apply_reading


def source_stage(cfg: Config, gaits: list[str], experiment: str, parent_run_id: str | None) -> str:
    """Path of the source clip: simulated when ``retarget.ablation.source`` is ``mpc``, else that file."""
    ab = cfg.retarget.ablation
    if ab.source != "mpc":
        return str(Path(ab.source).resolve())
    return go1_source(gaits, ab.seconds, cfg.gaits, experiment, parent_run_id)


@flow(name="ablation", log_prints=False)
def ablation_flow(preset: str | None = None, overrides: list[str] | None = None, gaits: list[str] | None = None,
                  variants: list[str] | None = None, out_dir: str | None = None, parallel: bool = False,
                  readings: list[str] | None = None, rates: list[float] | None = None) -> dict[str, Any]:
    """Run the ablation; returns the rows, the report's files and the parent run id.

    readings (default ``retarget.ablation.readings``) × rates (default ``retarget.ablation.rates``; none: the
    source's own) × gaits × variants cells; with several readings or any rate the rows carry ``reading`` and
    ``rate_hz`` and the relative changes are taken within each (reading, rate)."""
    cfg = load_config(preset, list(overrides or []))
    rc = cfg.retarget
    gaits = list(gaits or rc.ablation.gaits)
    variants = list(variants or rc.ablation.variants)
    for v in variants:
        rc.components_of(v)  # unknown variant -> ConfigError before anything runs
    readings = list(readings or rc.ablation.readings)
    rates = list(rates or rc.ablation.rates)
    cells = cell_params(rc, readings, rates, gaits, variants)
    experiment = flow_experiment("ablation", run_of(cfg).experiment_prefix)
    tags = {"gaits": ",".join(gaits), "variants": ",".join(variants), "readings": ",".join(readings),
            "rates": ",".join(f"{r:g}" for r in rates) or "source"}
    with tracked_run(experiment, "ablation", config=cfg.to_dict(["run", "retarget"]), tags=tags) as parent:
        source = source_stage(cfg, gaits, experiment, parent.run_id)
        with stage_run(experiment, "retarget", parent.run_id, tags={"cells": len(cells)}) as stage:
            run = {"source_clip": source, "_experiment": experiment, "_parent_run_id": stage.run_id,
                   "env_config": cfg.env}
            if parallel:  # one task per cell on the flow's task runner (Dask workers, see run_ablation)
                futures = [retarget_cell.submit(**run, **c) for c in cells]
                rows = [f.result() for f in futures]
            else:
                rows = [retarget_cell(**run, **c) for c in cells]
            stage.set_description(cells_markdown(rows))
        out = out_dir or str(state_dir() / "ablation" / parent.run_id)
        report = ablation_report(rows, out, experiment, parent.run_id)
        parent.set_description(summary_markdown(report["summary"], len(rows))
                               + "\n\n### Reproduction of §IV-A\n\n" + Path(report["reproduction_md"]).read_text())
    return {"rows": rows, "report": report, "parent_run_id": parent.run_id, "stage_run_id": stage.run_id,
            "experiment": experiment, "source": source}


def cell_params(rc: RetargetConfig, readings: Sequence[str], rates: Sequence[float], gaits: Sequence[str],
                variants: Sequence[str]) -> list[dict[str, Any]]:
    """The ``retarget_cell`` parameters (but the source and the runs) of every (reading, rate, gait, variant)
    cell, in that order. Every reading resolves and every rate is checked first (a ConfigError before anything
    runs); ``rate_hz`` and ``reading`` are given only when there are several readings or any rate (empty
    ``rates``: the source's own), so a plain ablation's cells are the transfer flow's and the sweep's."""
    rate_list: list[float | None] = [float(r) for r in rates] or [None]
    if any(r is not None and not r > 0 for r in rate_list):
        raise ConfigError(f"retarget.ablation.rates: expected positive rates in Hz, got {list(rates)}")
    configs = {name: apply_reading(rc, name) for name in readings}
    robots = {name: robot_files(c) or None for name, c in configs.items()}  # user robot files join the keys
    several = len(readings) > 1 or rate_list != [None]
    return [{"gait": g, "variant": v, "retarget_config": configs[name], "robots": robots[name],
             **({"rate_hz": rate, "reading": name} if several else {})}
            for name in readings for rate in rate_list for g in gaits for v in variants]


def cells_markdown(rows: list[dict[str, Any]]) -> str:
    """The retarget stage's description: one line per cell (gait, variant, metrics, checks)."""
    from tiangou.retarget.ablation import METRICS

    keys = [k for k in ("reading", "rate_hz") if any(k in r for r in rows)]
    from tiangou.retarget.ablation import DYNAMIC_COLUMNS

    columns = [*keys, "gait", "variant", *[m for m in (*METRICS, *DYNAMIC_COLUMNS) if any(m in r for r in rows)],
               "checks_passed", *(["dynamic_checks_passed"] if any("dynamic_checks_passed" in r for r in rows) else [])]
    return f"### Cells ({len(rows)})\n\n" + markdown_table(rows, columns)


def summary_markdown(summary_csv: str, cells: int) -> str:
    """The parent run's description: the per-variant summary (mean over gaits of the % columns)."""
    import pandas as pd

    avg = pd.read_csv(summary_csv, index_col=0)
    rows = [{"variant": v, **{c: float(x) for c, x in row.items()}} for v, row in avg.iterrows()]
    return (f"### Ablation summary\n\n{cells} cells; per variant, the mean over gaits of each change in % "
            "(vs IK and vs CAR). Table: `ablation/ablation.csv`, figures: `figures/`.\n\n"
            + markdown_table(rows, ["variant", *avg.columns]))


def run_ablation(preset: str | None = None, overrides: Sequence[str] = (), gaits: Sequence[str] | None = None,
                 variants: Sequence[str] | None = None, out_dir: str | None = None, workers: int = 1,
                 dask_address: str | None = None, readings: Sequence[str] | None = None,
                 rates: Sequence[float] | None = None) -> dict[str, Any]:
    """``ablation_flow`` with its cells on Dask when ``workers > 1`` or ``dask_address`` is given."""
    from tasks.dask_setup import make_task_runner

    runner = make_task_runner(workers, dask_address)
    args = (preset, list(overrides), list(gaits or []) or None, list(variants or []) or None, out_dir)
    more: dict[str, Any] = {"readings": list(readings or []) or None, "rates": [float(r) for r in rates or []] or None}
    if runner is None:
        return ablation_flow(*args, **more)
    return ablation_flow.with_options(task_runner=runner)(*args, True, **more)
