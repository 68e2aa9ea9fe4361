"""Flow ``evaluate``: a registered policy on the paper's tests, beside the champion; the champion alias moved.

One parent run (``evaluate:<policy>``) in experiment ``<prefix>-evaluate``; under it one run per
evaluated version (the candidate's and, when compared, the champion's), each holding its tables,
figures and HTML report (:mod:`tasks.evaluate`). A version already evaluated under the same
settings comes from the cache (keyed by its bundle's SHA-256).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from prefect import flow

from flows.sections import run_of
from tasks.evaluate import bundle_evaluation_task, evaluate_and_promote
from tasks.tracking import flow_experiment, markdown_table, tracked_run
from tiangou.config import load_config


@flow(name="evaluate", log_prints=False, validate_parameters=False)
def evaluate_flow(preset: str | None = None, overrides: Sequence[str] = (), alias: str | None = None,
                  version: int | None = None, run_id: str | None = None, report: str | None = None) -> dict[str, Any]:
    """Evaluate the chosen version (default alias ``candidate``) and choose the champion; the outcome."""
    from flows.stage_runner import run_stage

    cfg = load_config(preset, list(overrides))
    experiment = flow_experiment("evaluate", run_of(cfg).experiment_prefix)
    which = f"v{version}" if version is not None else f"run {run_id}" if run_id else f"@{alias or 'candidate'}"
    with tracked_run(experiment, f"evaluate:{which}", config={"evaluate": cfg.section("evaluate").model_dump(mode="json")},
                     tags={"stage": "evaluate"}) as parent:
        def cached(**kw: Any) -> dict[str, Any]:
            return run_stage("evaluate", bundle_evaluation_task, **kw).result

        out = evaluate_and_promote(cfg.evaluate, cfg.deploy, cfg.gaits, alias, version, run_id, experiment,
                                   parent.run_id, report, evaluate_fn=cached)
        cmp = out["comparison"]
        parent.log_dict(cmp, "comparison.json")
        parent.log_metrics({f"candidate.{k}": v for k, v in out["candidate"]["key"].items()})
        parent.set_tags({"decision": cmp["decision"], "champion": cmp["champion_after"]})
        parent.set_description(f"### Evaluation of {cmp['candidate']}: {cmp['decision']} ({cmp['reason']})\n\n"
                               + markdown_table(out["candidate"]["summary"],
                                                ["measure", "unit", "measured", "paper", "goal", "verdict"], digits=3))
    return {**out, "parent_run_id": parent.run_id, "experiment": experiment}
