"""Flow ``bo``: Bayesian optimisation of PPO — trials as tasks, asynchronous, resumable.

The study (suggest/observe, :class:`tiangou.bo.Study`) is the flow's own scheduling state and
lives in this process; only the trials run as tasks — on Prefect's thread pool by default, on a
Dask LocalCluster with ``bo.workers > 1`` or on an existing scheduler with ``bo.dask_address``.
Up to ``workers`` trials run at once; each result is observed as it arrives and the freed worker
gets a new Thompson suggestion at once. The study file is rewritten after every observation, so
running the same command again resumes: interrupted trials run first, completed ones never rerun.
The flow holds the study's writer lock while it runs (:meth:`tiangou.bo.Study.locked`): a second
run of the same study is refused with a message naming the first.

A failed trial (a NaN return, a diverged training) is recorded and the study goes on. Any other
exception from a trial is a bug or a bad setup and stops the study: the trials still running are
collected, the crashed trial stays pending with the traceback in its ``error`` (so a resume runs
it again), the parent run gets the ``bo.crash`` tag and ``crash/trial-NNN.txt``, and the exception
is re-raised.

Runs: the study's run (the flow's parent, or the ``bo`` stage's run under another flow's parent
when ``parent_run_id`` is given) → one run per trial; the study's summary (counts, the best
configuration, the top of the posterior table) is the study run's description.
"""

from __future__ import annotations

import json
import re
import tempfile
import traceback
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, cast

from prefect import flow
from prefect.futures import as_completed

from flows.transfer_state import StudyBest
from tasks.bo import TRACEBACK_ATTR, bo_trial, check_objective, ppo_overrides
from tasks.tracking import flow_experiment, markdown_table, tracked_run
from tiangou.bo import SearchSpace, Study
from tiangou.bo.answer import posterior_at
from tiangou.bo.report import convergence_plot, sampling_heatmap, write_posterior_table
from tiangou.config import deep_merge, load_config, stable_hash
from tiangou.errors import ConfigError, DataError
from tiangou.paths import conf_dir, state_dir

#: bo keys that do not change what a study is (so changing them continues the same study)
RUN_ONLY_KEYS = ("trials", "workers", "dask_address", "resume", "retrain_best", "hstar")
#: bo keys that change what a trial does, hashed through the trial settings (:func:`trial_settings`) instead of
#: the ``bo`` section: there they appear only when they do something (``bo.env`` merged into ``env``, ``cost``
#: only when it is not ``none``), so a study made before they existed keeps its file name
SETTINGS_KEYS = ("env", "cost", "wall_budget_s", "clip_reduce")


def trial_env(cfg: Any) -> dict[str, Any]:
    """The env section of every trial: ``env`` with ``bo.env`` merged in, validated (errors name ``bo.env``)."""
    from tiangou.sim.config import EnvConfig

    env = cfg.env.model_dump(mode="json")
    if not cfg.bo.env:
        return env
    try:
        return EnvConfig.model_validate(deep_merge(env, cfg.bo.env)).model_dump(mode="json")
    except ValueError as exc:
        raise ConfigError(f"bo.env: the trials' env overrides {cfg.bo.env} do not make a valid env section: "
                          f"{exc}") from None


def trial_settings(cfg: Any, space: SearchSpace) -> dict[str, Any]:
    """What every trial of the objective needs, as plain data (it travels to Dask workers)."""
    bo = cfg.bo
    if bo.objective == "synthetic":
        return {"space": space.to_dict(), "synthetic": bo.synthetic.model_dump(mode="json")}
    train = {**cfg.train.model_dump(mode="json"), **bo.train}
    # a trial's update runs on torch_threads (bo.workers trials fill the cores; update_threads trains bitwise
    # alike), so the final training's train.update_threads neither reaches the trials nor changes the study's hash
    train["update_threads"] = None
    # likewise the split update (a second thread; bitwise the same training): off in the trials, out of the hash
    train.pop("split_update", None)
    settings = {"ppo": cfg.ppo.model_dump(mode="json"), "train": train, "env": trial_env(cfg),
                "clips": [str(c) for c in train.get("clips", [])]}
    if bo.cost != "none":  # absent at the default: the settings (and the study's hash) are what they were
        settings["cost"] = {"mode": bo.cost, **({"wall_budget_s": bo.wall_budget_s} if bo.cost == "wall_budget" else {})}
    if bo.clip_reduce != "mean":  # absent at the default, likewise
        settings["clip_reduce"] = bo.clip_reduce
    return settings


def study_path(cfg: Any, settings: dict[str, Any]) -> Path:
    """``<state>/bo/<study>-<hash>.json``: the hash covers the study's definition and its objective.

    :data:`RUN_ONLY_KEYS` are left out (they do not change the study); :data:`SETTINGS_KEYS` enter through
    ``settings`` only, and there only when they are not at their defaults.
    """
    key = {k: v for k, v in cfg.bo.model_dump(mode="json").items() if k not in RUN_ONLY_KEYS + SETTINGS_KEYS}
    return state_dir() / "bo" / f"{cfg.bo.study}-{stable_hash({'bo': key, 'objective': settings})}.json"


#: a study file's name: ``<study>-<16 hex digits of the hash>.json``
STUDY_FILE = re.compile(r"^(?P<study>.+)-(?P<hash>[0-9a-f]{16})\.json$")


def study_files() -> list[Path]:
    """The study state files under ``<state>/bo/``, sorted by name."""
    folder = state_dir() / "bo"
    return sorted(p for p in folder.glob("*.json") if STUDY_FILE.match(p.name)) if folder.is_dir() else []


def configured_study(preset: str | None, overrides: Sequence[str]) -> Path:
    """The study file that ``run_bo(preset, overrides)`` would run or resume (nothing is run)."""
    cfg = load_config(preset, overrides)
    space = SearchSpace.from_yaml(cfg.bo.space)
    check_study_config(cfg, space)
    return study_path(cfg, trial_settings(cfg, space))


def _listing(files: list[Path]) -> str:
    return ", ".join(p.name for p in files) if files else "none"


def find_study(ref: str) -> Path:
    """The study file ``ref`` names: a path (it has a ``/`` or ends in ``.json``: as given, else under
    ``<state>/bo/``) or a study name (the one ``<state>/bo/<name>-<hash>.json``).

    :class:`ConfigError` naming the study and the files found when there is none, or several for a name.
    """
    folder = state_dir() / "bo"
    if "/" in ref or ref.endswith(".json"):
        for p in (Path(ref).expanduser(), folder / ref):
            if p.is_file():
                return p
        raise ConfigError(f"study {ref!r}: no such study file (nor under {folder}); study files found there: "
                          f"{_listing(study_files())}")
    mine = [p for p in study_files() if STUDY_FILE.match(p.name)["study"] == ref]  # type: ignore[index]
    if not mine:
        raise ConfigError(f"study {ref!r}: no study file {folder}/{ref}-<hash>.json; study files found there: "
                          f"{_listing(study_files())}")
    if len(mine) > 1:
        raise ConfigError(f"study {ref!r}: {len(mine)} study files of that name under {folder} ({_listing(mine)}), "
                          f"one per configuration; name one: study:<path>")
    return mine[0]


def study_best(path: Path, among: str = "grid") -> StudyBest:
    """What the final training takes from the study at ``path``: h* (the highest posterior mean, as the study's
    summary reports it) as PPO fields, and where it came from: the study's name and file, the completed trial
    that observed h* (the best of them when it ran more than once; None when h* was never run) and its value,
    h*'s posterior mean, the trial counts. ``among``: where h* is looked for (``bo.hstar``, :meth:`Study.best_index`).

    :class:`ConfigError` naming the study when the file cannot be read or has no completed trial.
    """
    try:
        study = Study.load(path)
    except DataError as exc:
        raise ConfigError(f"study file {path}: {exc}") from None
    m = STUDY_FILE.match(path.name)
    name = m["study"] if m else path.stem
    if not study.completed():
        raise ConfigError(f"study {name!r} ({path}) has no completed trial ({len(study.trials)} trials: "
                          f"{len(study.failed())} failed, {len(study.pending())} pending), so it has no best "
                          f"configuration")
    index = study.best_index(among)
    best = study.space.config(index)
    runs = [t for t in study.completed() if t.index == index]
    trial = max(runs, key=lambda t: cast(float, t.value)) if runs else None  # a complete trial has a value
    return StudyBest(study=name, file=str(path), config=best, ppo=ppo_overrides(best, source=str(path)),
                     trial=trial.id if trial else None, value=trial.value if trial else None,
                     average_return=(trial.extra.get("average_return", trial.value) if trial else None),
                     posterior_mean=posterior_at(study, index)[0],
                     complete=len(study.completed()), failed=len(study.failed()), trials=len(study.trials))


@contextmanager
def open_study(cfg: Any, space: SearchSpace, path: Path, timeout: float = 0.0) -> Iterator[Study]:
    """The study at ``path`` (resumed when ``bo.resume`` and it exists, else new), locked for this run.

    Another process holding it: :class:`~tiangou.errors.InUseError` after ``timeout`` s.
    """
    bo = cfg.bo
    with Study.locked(path, lambda: Study(space, bo.gp, bo.mode, bo.hierarchical, bo.seed, path),
                      resume=bo.resume, timeout=timeout) as study:
        yield study


def space_file(cfg: Any) -> Path:
    """The search-space file ``bo.space`` names (as :meth:`SearchSpace.from_yaml` resolves it)."""
    p = Path(cfg.bo.space)
    return p if p.is_absolute() or p.exists() else conf_dir() / p


def check_study_config(cfg: Any, space: SearchSpace) -> None:
    """Errors every trial would hit, before any runs: the objective's name, the space's PPO keys."""
    check_objective(cfg.bo.objective)
    if cfg.bo.clip_reduce != "mean" and cfg.bo.objective != "train":
        raise ConfigError(f"bo.clip_reduce={cfg.bo.clip_reduce} needs bo.objective=train (a trial evaluated on clips), "
                          f"not {cfg.bo.objective}")
    if cfg.bo.clip_reduce != "mean" and cfg.bo.cost == "per_second":
        raise ConfigError(f"bo.clip_reduce={cfg.bo.clip_reduce} with bo.cost=per_second: the untrained policy's "
                          f"return is an average over clips; use clip_reduce mean, or cost none or wall_budget")
    if cfg.bo.cost != "none" and cfg.bo.objective != "train":
        raise ConfigError(f"bo.cost={cfg.bo.cost} needs bo.objective=train (a trial that trains), "
                          f"not {cfg.bo.objective!r}")
    if cfg.bo.objective == "train":
        ppo_overrides(space.config(0), source=str(space_file(cfg)))  # every grid point has the same keys
        trial_env(cfg)


def _log_artifacts(parent: Any, study: Study) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        parent.log_artifact(convergence_plot(study, t / "fig7_convergence.png"), "figures")
        parent.log_artifact(sampling_heatmap(study, t / "fig8_sampling_heatmap.png"), "figures")
        parent.log_artifact(write_posterior_table(study, t / "posterior_table.csv"), "tables")
        study.save(t / "study.json")
        parent.log_artifact(t / "study.json", "study")


def run_trials(study: Study, target: int, workers: int, objective: str, settings: dict[str, Any],
               experiment: str, parent: Any) -> None:
    """Keep ``workers`` trials in flight until ``target`` trials exist and none is running."""
    queue = list(study.pending())  # interrupted by a previous kill (or a crash): these run first
    running: dict[Any, Any] = {}
    best = max((cast(float, t.value) for t in study.completed()), default=float("-inf"))  # complete: valued
    crash: Exception | None = None

    def submit(trial: Any) -> None:
        fut = bo_trial.submit(trial.id, trial.config, objective, settings, experiment, parent.run_id)
        running[fut] = trial

    while True:
        while crash is None and len(running) < workers:
            if queue:
                submit(queue.pop(0))
                continue
            room = min(workers - len(running), target - len(study.trials))
            new = study.suggest_trials(room) if room > 0 else []
            if not new:
                break
            for trial in new:
                submit(trial)
        if not running:
            break
        fut = next(as_completed(list(running)))
        trial = running.pop(fut)
        try:
            res = fut.result()
        except Exception as exc:  # not a failed trial (bo_trial returns those): stop submitting, drain, raise
            record_crash(study, trial, exc, parent)
            crash = crash or exc
            continue
        if res["status"] == "ok":
            extra = {k: res[k] for k in ("average_return", "untrained_return", "learn_seconds") if res.get(k) is not None}
            study.observe(trial.config, res["value"], seconds=res["seconds"], mlflow_run_id=res.get("mlflow_run_id"),
                          **extra)
            best = max(best, res["value"])
            parent.log_metrics({"trial_value": res["value"], "best_so_far": best}, step=trial.id)
        else:
            study.fail(trial.config, res.get("error", "failed"))
            parent.log_metrics({"trial_failed": 1.0}, step=trial.id)
    if crash is not None:
        raise crash


def record_crash(study: Study, trial: Any, exc: BaseException, parent: Any) -> None:
    """Keep a trial's crash: in the study (the trial stays pending) and on the study's MLflow run."""
    tb = getattr(exc, TRACEBACK_ATTR, None) or "".join(traceback.format_exception(exc))
    head = f"{type(exc).__name__}: {exc}"
    study.crashed(trial.id, f"{head}\n{tb}")
    try:  # the tracking store failing too must not hide the crash itself
        parent.set_tags({"bo.crash": f"trial {trial.id}: {head}"[:5000], "bo.crash_trial": trial.id})
        parent.log_text(tb, f"crash/trial-{trial.id:03d}.txt")
        parent.log_metrics({"trial_crashed": 1.0}, step=trial.id)
    except Exception:
        pass


def study_markdown(study: Study, summary: dict[str, Any], title: str, top: int = 5) -> str:
    """The study run's description: trial counts, the best configuration, the top of the posterior table."""
    text = f"### {title}\n\n" + markdown_table(
        [summary], ["trials", "complete", "failed", "best_observed", "best_posterior_mean", "best_posterior_sd"])
    if summary.get("best"):
        text += "\n\n**Best configuration** (by posterior mean)\n\n" + markdown_table([summary["best"]])
    if study.schedule is not None and study.schedule.defaulted():
        text += (f"\n\nPhase 1 held {', '.join(study.schedule.defaulted())} at the middle level (no `baseline` "
                 f"in the search space for them).")
    c = study.gp_config
    text += (f"\n\nSurrogate: {c.kernel} kernel, {'fitted (' + c.hyperprior + ' hyperprior)' if c.fit else 'fixed'} "
             f"hyperparameters; acquisition {c.acquisition}.")
    if study.completed():
        text += (f"\n\n**Top {top} by posterior mean** (all: `tables/posterior_table.csv`)\n\n"
                 + markdown_table(study.posterior_table(top)))
    return text


@flow(name="bo", log_prints=False, validate_parameters=False)
def bo_flow(preset: str | None = None, overrides: Sequence[str] = (), experiment: str | None = None,
            parent_run_id: str | None = None) -> dict[str, Any]:
    """Run (or resume) the study of ``bo``: ``bo.trials`` trials in all, then h* and the artifacts.

    ``experiment``/``parent_run_id``: open the study's run there, as the ``bo`` stage run of another
    flow's parent run (default: its own parent run in the ``bo`` experiment).
    """
    cfg = load_config(preset, overrides)
    bo = cfg.bo
    space = SearchSpace.from_yaml(bo.space)
    check_study_config(cfg, space)
    settings = trial_settings(cfg, space)
    path = study_path(cfg, settings)
    with open_study(cfg, space, path) as study:  # locked until the flow ends: one writer per study
        return _run_study(cfg, preset, overrides, study, path, settings, experiment, parent_run_id)


def _run_study(cfg: Any, preset: str | None, overrides: Sequence[str], study: Study, path: Path,
               settings: dict[str, Any], experiment: str | None, parent_run_id: str | None) -> dict[str, Any]:
    bo = cfg.bo
    experiment = experiment or flow_experiment("bo", cfg.run.experiment_prefix)
    sections = ["run", "bo"] + (["ppo", "train", "env"] if bo.objective == "train" else [])
    stage_tags = {"stage": "bo"} if parent_run_id else {}
    with tracked_run(experiment, f"study:{bo.study}:{bo.mode}", config=cfg.to_dict(sections),
                     parent_run_id=parent_run_id,
                     tags={"bo.study_path": str(path), "bo.objective": bo.objective,
                           "bo.resumed_trials": len(study.trials), **stage_tags}) as parent:
        run_trials(study, bo.trials, bo.workers, bo.objective, settings, experiment, parent)
        _log_artifacts(parent, study)
        summary: dict[str, Any] = {"study_path": str(path), "parent_run_id": parent.run_id, "experiment": experiment,
                                   "complete": len(study.completed()), "failed": len(study.failed()),
                                   "trials": len(study.trials)}
        if study.completed():
            index = study.best_index(bo.hstar)
            mean, sd = posterior_at(study, index)
            summary |= {"best": study.space.config(index), "hstar": bo.hstar,
                        "best_posterior_mean": mean, "best_posterior_sd": sd,
                        "best_observed": max(cast(float, t.value) for t in study.completed())}
            parent.log_metrics({"best_posterior_mean": summary["best_posterior_mean"],
                                "best_observed": summary["best_observed"]})
            parent.log_dict(summary["best"], "best_config.json")
        parent.log_metrics({"trials_complete": summary["complete"], "trials_failed": summary["failed"]})
        parent.set_description(study_markdown(study, summary, f"Study {bo.study} ({bo.mode}, {bo.objective})"))
        if bo.retrain_best and bo.objective == "train" and study.completed():
            from flows.train import train_flow

            sets = retrain_overrides(ppo_overrides(summary["best"]))
            summary["retrain"] = {"parent_run_id": train_flow(preset, [*overrides, *sets])["parent_run_id"]}
            parent.set_tags({"bo.retrain_run_id": summary["retrain"]["parent_run_id"]})
    return summary


def retrain_overrides(ppo: dict[str, Any]) -> list[str]:
    """``--set ppo.key=value`` lines for h* (floats written so YAML reads them back as floats)."""
    out = []
    for k, v in ppo.items():
        text = json.dumps(v)
        if isinstance(v, float) and "." not in text and "e" in text:
            text = text.replace("e", ".0e", 1)  # YAML 1.1 reads 5e-05 as a string, 5.0e-05 as a float
        out.append(f"ppo.{k}={text}")
    return out


def run_bo(preset: str | None = None, overrides: Sequence[str] = (), experiment: str | None = None,
           parent_run_id: str | None = None) -> dict[str, Any]:
    """``bo_flow`` on the task runner that ``bo.workers`` / ``bo.dask_address`` ask for."""
    from tasks.dask_setup import (
        default_dask_address,
        existing_cluster_workers,
        make_task_runner,
        shared_prefect_api,
    )

    cfg = load_config(preset, overrides)
    address = default_dask_address(cfg.bo.dask_address, cfg.bo.workers)  # $TIANGOU_DASK_ADDRESS on the stack
    if address and address != cfg.bo.dask_address:
        overrides = [*overrides, f"bo.dask_address={address}"]
        cfg = load_config(preset, overrides)
    check_study_config(cfg, SearchSpace.from_yaml(cfg.bo.space))  # a bad setup fails before any server starts
    shared_prefect_api()
    if make_task_runner(cfg.bo.workers, cfg.bo.dask_address) is None:
        return bo_flow(preset, list(overrides), experiment, parent_run_id)
    overrides = list(overrides)
    if cfg.bo.dask_address:
        n = existing_cluster_workers(cfg.bo.dask_address)
        if cfg.bo.workers == 1:  # unless told otherwise, keep every worker of the cluster busy
            overrides.append(f"bo.workers={n}")
    runner = make_task_runner(cfg.bo.workers, cfg.bo.dask_address)  # again: now it forwards the API URL
    return bo_flow.with_options(task_runner=runner)(preset, overrides, experiment, parent_run_id)
