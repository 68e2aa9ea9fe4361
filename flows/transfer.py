"""Flow ``transfer``: the end-to-end pipeline.

robots → source (Go1 under MPC, or an ingested log) → retarget (CAR clips of ``transfer.train_gaits``)
→ ablation (readings × rates × gaits × variants, table, reproduction table and Fig. 3–6) → bo (``transfer.ppo_from``:
run or resume the study of the ``bo`` section, or read a finished one; skipped for the baseline) → train (on the
bo stage's h*, recorded as the ``ppo.source*`` and ``hstar.*`` tags of the train stage's run and the parent run)
→ pick (when ``transfer.pick.enabled``: every ``every``-th checkpoint walked through the robot agent on the joystick
sequence, the best by ``transfer.pick.rule`` kept instead of the last: :mod:`tasks.pick`) → register (export, MLflow model ``train.register_name`` with ``train.register_alias``, with the deploy
bundle) → evaluate (average return, trained vs untrained, in the env; then, when ``transfer.evaluate_policy``,
the registered policy through the robot agent on the paper's tests, compared with the ``champion``,
which moves to it only when it is better: :mod:`tasks.evaluate`) → deploy (when ``transfer.deploy``: push the registered version to the robot agent at
``deploy.lcm_url`` and move the alias ``deployed`` to it; never cached, it acts on a robot).

Each stage is one or more cached tasks with their own child runs under this flow's parent run; a
cached stage gets a "(cached)" child run pointing at the run that made it. ``refresh`` names
stages to rerun regardless of the cache (downstream stages rerun only where their inputs' contents
changed); ``only`` runs one stage, reading every upstream stage from the cache.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, cast

from prefect import flow

from flows.sections import run_of, transfer_of
from flows.stage_runner import StageOutcome, close_stage, record_cached, run_stage
from flows.transfer_bo import bo_stage, source_tags, source_text
from flows.transfer_state import (
    EvaluateResult,
    RetargetResult,
    SourceResult,
    StageMode,
    TrainSections,
    TransferState,
)
from tasks.results import (
    DeployResult,
    PickResult,
    PolicyEvaluation,
    RegisterResult,
    RetargetRow,
    RobotCard,
    TrainResult,
)
from tasks.robots import robot_card
from tasks.tracking import flow_experiment, stage_run, stage_summary_markdown, tracked_run
from tiangou.config import Config, load_config
from tiangou.errors import ConfigError
from tiangou.render.settings import VideoSettings
from tiangou.robots.spec import robot_yaml

#: stage names in pipeline order
STAGES: tuple[str, ...] = ("robots", "source", "retarget", "ablation", "bo", "train", "pick", "register", "evaluate",
                           "deploy")


def _combine(name: str, outcomes: list[StageOutcome], result: Any) -> StageOutcome:
    return StageOutcome(name, result, all(o.cached for o in outcomes), sum(o.seconds for o in outcomes))


def _robots(cfg: Config, st: TransferState, mode: StageMode) -> StageOutcome:
    outs = [run_stage("robots", robot_card, robot_yaml=str(robot_yaml(n)), _experiment=st.experiment,
                      _parent_run_id=st.parent_run_id, load_margin=cfg.robots.load_margin,
                      payload_kg=cfg.robots.payload_kg, **mode) for n in cfg.robots.cards]
    cards = [cast(RobotCard, o.result) for o in outs]
    out = _combine("robots", outs, cards)
    out.metrics = {c["name"]: f"{c['mass_kg']:.1f} kg, ratio {c['body_leg_ratio']:.2f}" for c in cards}
    st.robots = cards
    return out


def _source(cfg: Config, st: TransferState, mode: StageMode) -> StageOutcome:
    from tasks.go1 import go1_source

    tr, ab = transfer_of(cfg), cfg.retarget.ablation
    # the ablation's gaits only when the ablation runs: a command preset simulates just what it trains on
    gaits = list(dict.fromkeys([*(ab.gaits if tr.ablation else []), *tr.train_gaits]))
    if tr.source == "mpc":
        out = run_stage("source", go1_source, gaits=gaits, seconds=ab.seconds,
                        gaits_config=cfg.gaits, _experiment=st.experiment,
                        _parent_run_id=st.parent_run_id, **mode)
        path = out.result
    else:
        from tasks.ingest import ingest

        out = run_stage("source", ingest, path=tr.source, format=None, robot=cfg.robots.source, fps=None,
                        _experiment=st.experiment, _parent_run_id=st.parent_run_id, **mode)
        path = out.result["clip"] if isinstance(out.result, dict) else out.result
    st.source = SourceResult(clip=str(path), gaits=gaits)
    out.result = st.source
    out.metrics = {"clip": str(path).rsplit("/", 1)[-1], "gaits": len(gaits)}
    return out


def _cells(cfg: Config, st: TransferState, mode: StageMode, stage: str, pairs: list[tuple[str, str]],
           parent_run_id: str, video: VideoSettings | None = None) -> list[StageOutcome]:
    """One cached retarget cell per (gait, variant), each a run under the stage's run ``parent_run_id``;
    ``video``: settings of the source-beside-retargeted video each cell also films (None: none)."""
    from tasks.retarget import retarget_cell, robot_files

    rc = cfg.retarget
    robots = robot_files(rc) or None
    env = cfg.env
    extra: dict[str, Any] = {"video": video} if video is not None else {}  # absent, not None: the cache key
    source = st.need(st.source, "source")
    return [run_stage(stage, retarget_cell, source_clip=source["clip"], gait=g, variant=v, retarget_config=rc,
                      _experiment=st.experiment, _parent_run_id=parent_run_id, robots=robots, env_config=env,
                      **extra, **mode)
            for g, v in pairs]


def _retarget(cfg: Config, st: TransferState, mode: StageMode) -> StageOutcome:
    tr = transfer_of(cfg)
    with stage_run(st.experiment, "retarget", st.parent_run_id) as stage:
        video = tr.retarget_video if tr.retarget_video.enabled else None
        outs = _cells(cfg, st, mode, "retarget", [(g, tr.variant) for g in tr.train_gaits], stage.run_id, video)
        rows = [cast(RetargetRow, o.result) for o in outs]
        failed = [r["gait"] for r in rows if not r["checks"]["passed"]]
        if failed:
            raise ConfigError(f"retargeted clip(s) of {', '.join(failed)} fail the physical checks; see their MLflow runs")
        from tiangou.retarget.checks import DYNAMIC_CHECKS, failed_checks

        dynamic = {r["gait"]: [c for c in failed_checks(r["checks"]) if c in DYNAMIC_CHECKS] for r in rows}
        if cfg.retarget.dynamics.gate == "fail" and any(dynamic.values()):
            raise ConfigError("retargeted clip(s) fail the dynamic checks (retarget.dynamics.gate=fail): " + "; ".join(
                f"{g}: {', '.join(c)}" for g, c in dynamic.items() if c) + "; see their MLflow runs and docs/feasibility.md")
        st.retarget = RetargetResult(clips=[r["clip"] for r in rows], rows=rows)
        out = _combine("retarget", outs, st.retarget)
        out.metrics = {r["gait"]: f"{tr.variant}, EE vs Eq. 3 {r['ee_pos_l2_raw']:.3f} m, slip {r['foot_slip']:.2f} m, "
                                  f"joint vel {r['joint_vel_l2']:.1f} rad/s" + _dynamic_text(r, dynamic[r["gait"]])
                       for r in rows}
        return close_stage(stage, out)


def _dynamic_text(row: RetargetRow, failed: list[str]) -> str:
    """The retarget stage's dynamic figures of one clip, and the dynamic checks it fails (a warning)."""
    c = row["checks"]
    text = ""
    if "torque_ratio_p95" in c:
        text += (f", torque/limit p95 calf {c['torque_ratio_p95_calf']:.2f} thigh {c['torque_ratio_p95_thigh']:.2f}, "
                 f"{100 * c['frames_over_limit']:.0f}% frames over")
    if "zero_action_survival_s" in c:
        ratio = c["zero_action_speed_ratio"] if c["zero_action_speed_ratio"] == c["zero_action_speed_ratio"] \
            else c["zero_action_yaw_ratio"]
        text += f", zero-action ratio {ratio:.2f}, survives {c['zero_action_survival_s']:.1f} s"
    return text + (f" — WARNING fails {', '.join(failed)}" if failed else "")


def _ablation(cfg: Config, st: TransferState, mode: StageMode) -> StageOutcome:
    from tasks.retarget import ablation_report

    if not transfer_of(cfg).ablation:
        return StageOutcome("ablation", None, False, 0.0, {"skipped": "transfer.ablation=false"}, skipped=True)
    from flows.ablation import cell_params, summary_markdown
    from tasks.retarget import retarget_cell
    from tiangou.paths import state_dir

    ab, tr = cfg.retarget.ablation, transfer_of(cfg)
    cells = cell_params(cfg.retarget, ab.readings, ab.rates, ab.gaits, ab.variants)
    if tr.retarget_video.enabled:  # a cell the retarget stage filmed is the same cell here: one key, computed once
        video = tr.retarget_video
        filmed = {(g, tr.variant) for g in tr.train_gaits}
        cells = [{**c, "video": video} if "reading" not in c and (c["gait"], c["variant"]) in filmed else c
                 for c in cells]
    source = st.need(st.source, "source")
    with stage_run(st.experiment, "ablation", st.parent_run_id) as stage:
        env = cfg.env
        outs = [run_stage("ablation", retarget_cell, source_clip=source["clip"], _experiment=st.experiment,
                          _parent_run_id=stage.run_id, env_config=env, **c, **mode) for c in cells]
        report = ablation_report([o.result for o in outs], str(state_dir() / "ablation" / stage.run_id),
                                 st.experiment, stage.run_id)
        st.ablation = report
        out = _combine("ablation", outs, report)
        out.metrics = {"cells": len(outs), "table": "ablation/ablation.csv"}
        summary = report.get("summary") if isinstance(report, dict) else None
        return close_stage(stage, out, summary_markdown(summary, len(outs)) if summary else None)


def _train_sections(cfg: Config, st: TransferState) -> TrainSections:
    """The sections and clips of the final training: h* of the bo stage when it ran; resolved once."""
    if st.train_sections is None:
        bo = st.need(st.bo, "bo")
        tuned = load_config(st.preset, [*st.overrides, *bo["overrides"]]) if bo["overrides"] else cfg
        st.train_sections = TrainSections(ppo=tuned.ppo, train=tuned.train, env=tuned.env,
                                          clips=list(st.need(st.retarget, "retarget")["clips"]))
    return st.train_sections


def _train(cfg: Config, st: TransferState, mode: StageMode) -> StageOutcome:
    from tasks.train import train_task

    ts = _train_sections(cfg, st)
    out = run_stage("train", train_task, ppo=ts.ppo, train=ts.train, env=ts.env, clip_paths=ts.clips, resume_from=None,
                    _experiment=st.experiment, _parent_run_id=st.parent_run_id, **mode)
    st.train = result = cast(TrainResult, out.result)
    tags = st.ppo_source or source_tags("baseline")
    if out.cached:  # this flow's "(cached)" run of the stage carries them (the run that trained keeps its own)
        out.tags = tags
    else:
        from tasks.tracking import TrackedRun

        TrackedRun(result["mlflow_run_id"]).set_tags(tags)
    best = st.bo.get("best") if st.bo else None
    out.metrics = {"env_steps": result["env_steps"], "train_s": round(result["seconds"], 1),
                   "ppo.source": source_text(tags["ppo.source"], best)}
    return out


def _final_checkpoint(st: TransferState) -> str:
    """The checkpoint the register and evaluate stages take: the pick stage's when it ran, else the last."""
    return st.pick["checkpoint"] if st.pick else st.need(st.train, "train")["checkpoint"]


def _pick(cfg: Config, st: TransferState, mode: StageMode) -> StageOutcome:
    from tasks.pick import pick_task
    from tiangou.evaluate.pick import checkpoints, describe

    pc = transfer_of(cfg).pick
    if not pc.enabled:
        return StageOutcome("pick", None, False, 0.0, {"skipped": "transfer.pick.enabled=false (the last checkpoint)"},
                            skipped=True)
    ts = _train_sections(cfg, st)
    trained = st.need(st.train, "train")
    found = checkpoints(trained["log_dir"], pc.every, pc.start)
    out = run_stage("pick", pick_task, checkpoints=[p for _, p in found], iterations=[i for i, _ in found],
                    ppo=ts.ppo, env=ts.env, clip_paths=ts.clips, pick=pc, evaluate=cfg.evaluate, deploy=cfg.deploy,
                    gaits=cfg.gaits, _experiment=st.experiment, _parent_run_id=st.parent_run_id, **mode)
    st.pick = result = cast(PickResult, out.result)
    out.metrics = {"walked": len(result["rows"]), "rule": result["rule"], "picked": describe(result["best"])}
    return out


def _evaluate(cfg: Config, st: TransferState, mode: StageMode) -> StageOutcome:
    from tasks.evaluate import bundle_evaluation_task, evaluate_and_promote
    from tasks.train import evaluate_task

    ts = _train_sections(cfg, st)
    trained = st.need(st.train, "train")
    with stage_run(st.experiment, "evaluate", st.parent_run_id) as stage:
        common: dict[str, Any] = {"ppo": ts.ppo, "train": ts.train, "env": ts.env, "clip_paths": ts.clips,
                                  "_experiment": st.experiment, "_parent_run_id": stage.run_id, **mode}
        outs = [run_stage("evaluate", evaluate_task, checkpoint=_final_checkpoint(st), label="trained", **common)]
        if trained.get("initial_checkpoint"):
            outs.append(run_stage("evaluate", evaluate_task, checkpoint=trained["initial_checkpoint"],
                                  label="untrained", **common))
        result = EvaluateResult(trained=cast(PolicyEvaluation, outs[0].result),
                                untrained=cast(PolicyEvaluation, outs[1].result) if len(outs) > 1 else None)
        registered = st.register
        policy = None
        if transfer_of(cfg).evaluate_policy and registered:
            import time

            start = time.perf_counter()

            hits: list[bool] = []

            def cached_evaluation(**kw: Any) -> dict[str, Any]:
                o = run_stage("evaluate", bundle_evaluation_task, **kw, **mode)
                hits.append(o.cached)
                return o.result

            policy = evaluate_and_promote(cfg.evaluate, cfg.deploy, cfg.gaits, version=int(registered["version"]),
                                          experiment=st.experiment, parent_run_id=stage.run_id,
                                          evaluate_fn=cached_evaluation)
            result["policy"] = {**policy["candidate"], "comparison": policy["comparison"]}
            outs.append(StageOutcome("evaluate", None, all(hits), time.perf_counter() - start))
        st.evaluate = result
        out = _combine("evaluate", outs, result)
        out.metrics = {"return": round(result["trained"]["average_return"], 3)}
        if result["untrained"]:
            out.metrics["untrained"] = round(result["untrained"]["average_return"], 3)
        from tiangou.learn.clip_metrics import per_clip_from_metrics

        clips = per_clip_from_metrics(cast(dict[str, float], result["trained"]))
        if len(clips) > 1:  # one average over clips hides the one that fails
            out.metrics.update({f"clip {name}": f"survival {f['survival']:.2f}, v {f['forward_mps']:+.2f}/"
                                f"{f['command_forward_mps']:+.2f} m/s, yaw {f['yaw_radps']:+.2f}/"
                                f"{f['command_yaw_radps']:+.2f} rad/s" for name, f in clips.items()})
        if policy:
            key, cmp = policy["candidate"]["key"], policy["comparison"]
            out.metrics.update({"survival": round(key["survival"], 3), "tracking_error": round(key["tracking_error"], 3),
                                "champion": f"{cmp['decision']} ({cmp['champion_after']})"})
        elif not transfer_of(cfg).evaluate_policy:
            out.metrics["policy"] = "skipped (transfer.evaluate_policy=false)"
        else:
            out.metrics["policy"] = "skipped (no registered policy)"
        return close_stage(stage, out, record=result, record_name="evaluate.json")


def _register(cfg: Config, st: TransferState, mode: StageMode) -> StageOutcome:
    from tasks.train import export_task

    if not transfer_of(cfg).register_policy:
        return StageOutcome("register", None, False, 0.0, {"skipped": "transfer.register_policy=false"}, skipped=True)
    ts = _train_sections(cfg, st)
    out = run_stage("register", export_task, checkpoint=_final_checkpoint(st), ppo=ts.ppo,
                    train=ts.train, env=ts.env, clip_paths=ts.clips, _experiment=st.experiment,
                    _parent_run_id=st.parent_run_id, **mode)
    st.register = result = cast(RegisterResult, out.result)
    out.metrics = {k: result[k] for k in ("registered_name", "version", "alias") if k in result}
    return out


def _deploy(cfg: Config, st: TransferState, mode: StageMode) -> StageOutcome:
    import time

    from tasks.deploy import deploy_task

    if not transfer_of(cfg).deploy:
        return StageOutcome("deploy", None, False, 0.0, {"skipped": "transfer.deploy=false (no robot agent asked for)"},
                            skipped=True)
    registered = st.register
    if not registered:
        raise ConfigError("transfer.deploy=true needs the register stage (transfer.register_policy=true)")
    start = time.perf_counter()
    result = cast(DeployResult, deploy_task(cfg.deploy, version=int(registered["version"]),
                                            _experiment=st.experiment, _parent_run_id=st.parent_run_id))
    st.deploy = result
    out = StageOutcome("deploy", result, False, time.perf_counter() - start)
    out.metrics = {"policy": result["policy_id"], "target": result["target"], "ack": result["status"],
                   "push_s": round(result["seconds"], 2)}
    return out


STAGE_FUNCS: dict[str, Callable[[Config, TransferState, StageMode], StageOutcome]] = {"robots": _robots, "source": _source, "retarget": _retarget, "ablation": _ablation, "bo": bo_stage,
               "train": _train, "pick": _pick, "evaluate": _evaluate, "register": _register, "deploy": _deploy}


def _run_ids(result: Any) -> list[str]:
    """MLflow run ids a stage's result names (``mlflow_run_id`` keys, in dicts or lists of dicts)."""
    if isinstance(result, dict):
        items = [result, *[v for v in result.values() if isinstance(v, dict | list)]]
    else:
        items = result if isinstance(result, list) else [result]
    flat: list[Any] = []
    for it in items:
        flat.extend(it if isinstance(it, list) else [it])
    return [str(r["mlflow_run_id"]) for r in flat if isinstance(r, dict) and r.get("mlflow_run_id")]


@flow(name="transfer", log_prints=False, validate_parameters=False)
def transfer_flow(preset: str | None = "quick", overrides: list[str] | None = None, refresh: list[str] | None = None,
                  only: str | None = None, until: str | None = None,
                  progress: Callable[[str, dict[str, Any] | None], None] | None = None) -> dict[str, Any]:
    """Run the stages in order (up to ``until``); returns a summary (stage rows and the parent run id).

    ``progress(stage, None)`` is called when a stage starts and ``progress(stage, row)`` when it ends.
    """
    import time

    from tasks import timings

    body_start = time.perf_counter()
    refresh = list(refresh or [])
    overrides = list(overrides or [])
    for name in [*refresh, *[s for s in (only, until) if s]]:
        if name not in STAGES:
            raise ConfigError(f"unknown stage {name!r} (stages: {', '.join(STAGES)})")
    cfg = load_config(preset, overrides)
    experiment = flow_experiment("transfer", run_of(cfg).experiment_prefix)
    rows: list[dict[str, Any]] = []
    run_name = f"stage:{only}" if only else f"transfer:{preset or 'default'}"
    last = STAGES.index(only or until) if (only or until) else len(STAGES) - 1
    with tracked_run(experiment, run_name, config=cfg.to_dict()) as parent:
        state = TransferState(experiment=experiment, parent_run_id=parent.run_id, preset=preset, overrides=overrides)
        for i, name in enumerate(STAGES[: last + 1]):
            mode = StageMode(refresh=name in refresh, require_cached=only is not None and i < last)
            if progress:
                progress(name, None)
            outcome = STAGE_FUNCS[name](cfg, state, mode)  # the stage sets its own field of the state
            ids = _run_ids(outcome.result)
            if outcome.cached and ids and not outcome.own_run:
                record_cached(outcome, experiment, parent.run_id, ids)
            rows.append({"stage": name, "cached": outcome.cached, "skipped": outcome.skipped,
                         "seconds": round(outcome.seconds, 3), "metrics": outcome.metrics})
            parent.log_metrics({f"stage.{name}.seconds": outcome.seconds})
            if progress:
                progress(name, rows[-1])
        parent.log_dict(rows, "summary.json")
        parent.set_description(stage_summary_markdown(rows, title=run_name))
        parent.set_tags({"stages.cached": ",".join(r["stage"] for r in rows if r["cached"]) or "-",
                         "stages.skipped": ",".join(r["stage"] for r in rows if r["skipped"]) or "-"})
    timings.add("stages", sum(r["seconds"] for r in rows))
    timings.add("flow body", time.perf_counter() - body_start)
    return {"parent_run_id": parent.run_id, "experiment": experiment, "stages": rows,
            "registered": state.register}
