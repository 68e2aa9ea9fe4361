"""The transfer flow's ``bo`` stage: which PPO configuration the final training gets (``transfer.ppo_from``),
and the MLflow tags that say where it came from."""

from __future__ import annotations

import json
from typing import Any

from flows.sections import transfer_of
from flows.stage_runner import StageOutcome, close_stage
from flows.transfer_state import BoResult, RetargetResult, StageMode, StudyBest, TransferState
from tasks.tracking import stage_run
from tiangou.config import Config
from tiangou.errors import ConfigError


def source_tags(source: str, best: StudyBest | None = None) -> dict[str, Any]:
    """MLflow tags saying which PPO configuration trained the policy and where it came from.

    ``ppo.source``: ``baseline`` (the ppo section), ``bo`` (the study this flow ran or resumed) or ``study``
    (a study read by ``transfer.ppo_from: study:<ref>``); with a study, its name and file, the trial that
    observed h* and its value and average return, h*'s posterior mean, the trial counts, and h* itself
    (``hstar.<ppo field>``).
    """
    tags: dict[str, Any] = {"ppo.source": source}
    if best:
        none = "none (h* was not run)"
        tags |= {"ppo.source.study": best["study"], "ppo.source.file": best["file"],
                 "ppo.source.trial": none if best["trial"] is None else best["trial"],
                 "ppo.source.return": none if best["average_return"] is None else best["average_return"],
                 "ppo.source.value": none if best["value"] is None else best["value"],
                 "ppo.source.posterior_mean": best["posterior_mean"],
                 "ppo.source.trials": f"{best['complete']} complete, {best['failed']} failed of {best['trials']}"}
        tags |= {f"hstar.{k}": v for k, v in best["ppo"].items()}
    return tags


def kept_tags(cfg: Config, keep: list[str]) -> dict[str, Any]:
    """``ppo.kept``: the ppo fields that ``transfer.ppo_keep`` held at the ppo section's values over h*, with them."""
    if not keep:
        return {}
    ppo = cfg.ppo.model_dump(mode="json", include=set(keep))
    return {"ppo.kept": ", ".join(f"{k} {ppo[k]}" for k in keep)}


def source_text(source: str, best: StudyBest | None) -> str:
    """The source in a line of the stage table."""
    if not best:
        return source
    trial = "h* not run" if best["trial"] is None else f"trial {best['trial']}, return {best['average_return']:.3f}"
    return f"{source}: study {best['study']} ({best['file'].rsplit('/', 1)[-1]}), {trial}"


def hstar_text(ppo: dict[str, Any]) -> str:
    return ", ".join(f"{k} {v}" for k, v in ppo.items())


def set_override(key: str, value: Any) -> str:
    """``key=value`` as a ``--set`` override, the value written as JSON (YAML reads it back as it was: a path
    with a comma, a colon or a bracket stays one string)."""
    return f"{key}={json.dumps(value)}"


def study_clips(retarget: RetargetResult, gaits: list[str] | None) -> list[str]:
    """The clips the bo stage's trials train on: the retarget stage's clips of ``gaits`` in that order (None: all)."""
    if gaits is None:
        return list(retarget["clips"])
    by_gait = {row["gait"]: row["clip"] for row in retarget["rows"]}
    missing = [g for g in gaits if g not in by_gait]
    if missing:
        raise ConfigError(f"transfer.bo_gaits: no retargeted clip of {', '.join(missing)} "
                          f"(the retarget stage made {', '.join(by_gait) or 'none'})")
    return [by_gait[g] for g in gaits]


def bo_stage(cfg: Config, st: TransferState, mode: StageMode) -> StageOutcome:
    """The PPO configuration of the final training (``transfer.ppo_from``): the baseline, the best of the study
    this stage runs or resumes (``bo``), or the best of a study already run (``study:<ref>``)."""
    import time
    from pathlib import Path

    from flows.bo import configured_study, find_study, retrain_overrides, run_bo, study_best
    from tasks.tracking import TrackedRun

    tr = transfer_of(cfg)
    source = tr.ppo_source
    parent = TrackedRun(st.parent_run_id)
    if source == "baseline":
        st.ppo_source = source_tags("baseline")
        parent.set_tags(st.ppo_source)
        st.bo = BoResult(overrides=[], source="baseline")
        return StageOutcome("bo", st.bo, False, 0.0,
                            {"skipped": "transfer.ppo_from=baseline (the ppo section as it is)",
                             "ppo.source": "baseline"}, skipped=True)
    if tr.optimise and source == "study":
        raise ConfigError(f"transfer.optimise=true and transfer.ppo_from={tr.ppo_from} contradict each other: "
                          f"set one (ppo_from: bo runs the study, study:<ref> reads one)")
    start = time.perf_counter()
    clips = study_clips(st.need(st.retarget, "retarget"), tr.bo_gaits)
    bo_overrides = [*st.overrides, set_override("train.clips", clips), "bo.retrain_best=false"]
    summary: dict[str, Any] | None = None
    if source == "study":
        path = find_study(str(tr.study_ref))
    elif mode["require_cached"]:  # `tiangou stage <later stage>`: read the study, run no trial
        path = configured_study(st.preset, bo_overrides)
        if not path.is_file():
            raise ConfigError(f"stage 'bo' has no study for this configuration ({path}): run `tiangou run transfer` "
                              f"(same --preset/--set) or `tiangou stage bo` first")
    else:
        summary = run_bo(st.preset, bo_overrides, experiment=st.experiment, parent_run_id=st.parent_run_id)
        path = Path(summary["study_path"])
    try:
        best = study_best(path, cfg.bo.hstar)
    except ConfigError as exc:
        hint = (" (every trial failed or none ran: see the study's MLflow run)" if source == "bo" else
                "; run it first (tiangou bo with its configuration, or transfer.ppo_from=bo)")
        raise ConfigError(f"transfer.ppo_from={tr.ppo_from}: {exc}{hint}") from None
    sets = retrain_overrides({k: v for k, v in best["ppo"].items() if k not in tr.ppo_keep})
    st.ppo_source = tags = source_tags(source, best) | kept_tags(cfg, tr.ppo_keep)
    tags["hstar.among"] = cfg.bo.hstar
    if source == "bo" and tr.bo_gaits is not None:
        tags["bo.gaits"] = ", ".join(tr.bo_gaits)
    parent.set_tags(tags)
    if summary is not None:  # the study's run is this stage's run
        TrackedRun(summary["parent_run_id"]).set_tags(tags)
    st.bo = BoResult(overrides=sets, summary=summary, source=source, best=best)
    out = StageOutcome("bo", st.bo, False, time.perf_counter() - start)
    out.metrics = {"ppo.source": source_text(source, best), "trials": best["trials"], "complete": best["complete"],
                   "h*": hstar_text(best["ppo"])}
    if "ppo.kept" in tags:
        out.metrics["kept over h*"] = tags["ppo.kept"]
    if best["complete"]:
        out.metrics["posterior_mean"] = round(best["posterior_mean"], 3)
    if summary is None:
        out.metrics["ran"] = "no trial (read the study file)"
        with stage_run(st.experiment, "bo", st.parent_run_id, tags=tags) as stage:
            stage.log_dict(best, "best_config.json")
            close_stage(stage, out)
    else:
        out.metrics["best_observed"] = round(summary.get("best_observed", float("nan")), 3)
    return out
