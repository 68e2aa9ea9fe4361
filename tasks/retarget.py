"""Retargeting stage tasks: the Go1 MPC source clip, one cached cell per (gait, variant), the report."""

from __future__ import annotations

import os
import uuid
from pathlib import Path
from typing import Any

import pandas as pd
from prefect import task

from tasks.caching import file_hash
from tasks.stage_store import stage_task
from tasks.tracking import tracked_run
from tiangou.config import section_of, stable_hash
from tiangou.paths import atomic_write, state_dir
from tiangou.render.settings import VideoSettings
from tiangou.retarget import RetargetConfig, retarget
from tiangou.retarget.ablation import ablation_table, cell_row, summary
from tiangou.retarget.figures import ablation_figures
from tiangou.retarget.reproduction import reproduction_markdown, reproduction_table
from tiangou.retarget.sources import load_source
from tiangou.robots import load_robot
from tiangou.sim.config import EnvConfig

#: the report's files (under ``ablation/`` of the flow's run), besides the figures
REPORT_FILES = ("ablation.parquet", "ablation.csv", "ablation_summary.csv", "reproduction.csv", "reproduction.md")


def robot_files(retarget_config: RetargetConfig | dict[str, Any]) -> list[Path]:
    """The description files of the cell's source and target robots that are not shipped in ``conf/robots``
    (a YAML given by path, and the URDF it names), for the cell's cache key: the shipped ones are in every
    stage's key already, these would otherwise be keyed by their path only."""
    from tiangou.paths import conf_dir
    from tiangou.robots.spec import robot_yaml

    shipped = (conf_dir() / "robots").resolve()
    out: list[Path] = []
    rc = section_of(RetargetConfig, retarget_config)
    for name in (rc.source, rc.target):
        path = robot_yaml(name)
        if path.resolve().parent != shipped:
            spec = load_robot(path)
            out += [path, spec.urdf_path] if spec.model.urdf is not None else [path]
    return out


@stage_task("retarget-cell")
def retarget_cell(source_clip: Path, gait: str, variant: str, retarget_config: RetargetConfig, _experiment: str,
                  _parent_run_id: str | None = None, rate_hz: float | None = None,
                  reading: str | None = None, robots: list[Path] | None = None,
                  env_config: EnvConfig | None = None, video: VideoSettings | None = None) -> dict[str, Any]:
    """Retarget the ``gait`` frames of ``source_clip`` with ``variant``; its table row, checks and clip path.

    env_config: the env section, for the closed-loop check (zero-action hold) when
    ``retarget.dynamics.closed_loop.enabled`` (None: not run).

    rate_hz: resample the source to this rate first (None: its own); reading: the name of the reading whose
    options ``retarget_config`` already holds (recorded in the row, with the rate, when given); robots:
    :func:`robot_files` of the configuration (their contents join the cache key; not read here); video: the
    settings (:class:`tiangou.render.settings.VideoSettings`) of a video of the source beside the retargeted
    clip, logged under the cell's ``videos/`` (None: none)."""
    from tiangou.motion.resample import resample

    cfg = section_of(RetargetConfig, retarget_config)
    source, target = load_robot(cfg.source), load_robot(cfg.target)
    clip = load_source(source_clip, source).select_gait(gait)
    if rate_hz is not None and abs(rate_hz - clip.fps) > 1e-6:
        clip = resample(clip, rate_hz)
    keys: dict[str, Any] = {}
    if reading is not None or rate_hz is not None:  # the rate the retargeting runs at: after frame_stride
        keys = {"reading": reading or "platform", "rate_hz": round(clip.fps / cfg.frame_stride, 1)}
    label = "".join(f"{v}@" if k == "reading" else f"{v:g}Hz:" for k, v in keys.items())
    with tracked_run(_experiment, f"{label}{gait}:{variant}", parent_run_id=_parent_run_id,
                     tags={"stage": "retarget", "gait": gait, "variant": variant,
                           **{k: str(v) for k, v in keys.items()}}) as run:
        res = retarget(clip, source, target, cfg, variant)
        if env_config is not None:
            from tiangou.retarget.dynamics import closed_loop_check

            res.checks.update(closed_loop_check(res.clip, section_of(EnvConfig, env_config), cfg.dynamics))
        folder = state_dir() / "retarget" / stable_hash([file_hash(source_clip), cfg.model_dump(mode="json"), rate_hz])
        path = res.clip.save(folder / f"{gait.replace(' ', '_')}_{variant}.parquet")
        run.log_params({"gait": gait, "variant": variant, **keys, **res.components.model_dump(),
                        "ik.backend": cfg.ik.backend, "rs.weight": cfg.rs.weight, "jl.weight": cfg.jl.weight,
                        "cc.reference": cfg.cc.reference, "hz.mode": cfg.hz.mode})
        run.log_metrics({**res.metrics, "checks_passed": float(res.checks["passed"]),
                         **{k: float(v) for k, v in res.checks.items()
                            if isinstance(v, int | float) and not isinstance(v, bool) and v == v},
                         **{k: float(v) for k, v in res.feasibility.items() if isinstance(v, int | float)}})
        run.log_dict(res.checks, "checks.json")
        run.log_artifact(path, "clips")
        row = {**cell_row(gait, res, **keys), "checks": res.checks, "clip": str(path), "mlflow_run_id": run.run_id}
        if video is not None:
            from tiangou.render.walks import film_retarget

            stem = folder / "videos" / f"{gait.replace(' ', '_')}_{variant}"
            film = film_retarget(clip, res.clip, section_of(VideoSettings, video), stem.with_suffix(".webm"),
                                 poster=stem.with_suffix(".png"))
            run.log_artifact(film.video.path, "videos")
            if film.poster is not None:
                run.log_artifact(film.poster, "videos")
            row["video"] = str(film.video.path)
        return row


@task(name="ablation-report")
def ablation_report(rows: list[dict[str, Any]], out_dir: str, _experiment: str, _run_id: str) -> dict[str, Any]:
    """The ablation table (parquet, CSV), its per-variant summary and Fig. 3–6 in ``out_dir``, logged to run
    ``_run_id``.

    The files are built once per content — the cells' figures and the code that draws them
    (:func:`tasks.caching.code_hash`) — under ``<state>/ablation/built/<hash>``, and copied from there: a
    fully cached ablation does not redraw its four figures (about 2 s on this kind of machine)."""
    import shutil

    from tasks.caching import code_hash, dependency_versions
    from tasks.tracking import TrackedRun

    # A cache of its own beside Prefect's, on purpose: every call must copy the files into its ``out_dir`` and log
    # them to its flow's run (``_run_id``), which a Prefect cache hit would skip, while the costly part (the
    # table and figures) depends on the cells' content only. Keyed by that content and this module's code, it is
    # built once into a folder renamed into place whole, so it needs no lock and no record of its own.
    cells = [{k: v for k, v in r.items() if k not in ("checks", "clip", "mlflow_run_id")} for r in rows]
    built = state_dir() / "ablation" / "built" / stable_hash([cells, code_hash(__name__), dependency_versions()], 24)
    if not (built / "complete").exists():
        part = built.with_name(f".{built.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.partial")
        part.mkdir(parents=True)
        try:
            table = ablation_table(cells)
            table.to_parquet(part / "ablation.parquet", index=False)
            table.to_csv(part / "ablation.csv", index=False, float_format="%.6g")
            summary(table).to_csv(part / "ablation_summary.csv", float_format="%.4g")
            repro = reproduction_table(table)
            repro.to_csv(part / "reproduction.csv", index=False, float_format="%.4g")
            (part / "reproduction.md").write_text(reproduction_markdown(repro))
            ablation_figures(table, part / "figures")
            (part / "complete").write_text("")
            try:
                part.rename(built)
            except OSError:  # another process built the same report meanwhile: theirs is identical
                pass
        finally:
            shutil.rmtree(part, ignore_errors=True)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for name in REPORT_FILES:
        with atomic_write(out / name) as tmp:
            shutil.copyfile(built / name, tmp)
    figures = []
    for fig in sorted((built / "figures").iterdir()):
        with atomic_write(out / "figures" / fig.name) as tmp:
            shutil.copyfile(fig, tmp)
        figures.append(out / "figures" / fig.name)
    avg = pd.read_csv(out / "ablation_summary.csv", index_col=0)
    run = TrackedRun(_run_id)
    for name in REPORT_FILES:
        run.log_artifact(out / name, "ablation")
    run.log_artifact(out / "figures", "figures")
    run.log_metrics({f"{v}.{c}": float(x) for v, row in avg.iterrows() for c, x in row.items() if x == x})
    return {"table": str(out / "ablation.csv"), "parquet": str(out / "ablation.parquet"),
            "summary": str(out / "ablation_summary.csv"), "reproduction": str(out / "reproduction.csv"),
            "reproduction_md": str(out / "reproduction.md"), "figures": [str(p) for p in figures]}
