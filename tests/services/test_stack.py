"""Flows on the lab's service stack: concurrent flows and a BO study on one store, a Dask worker killed mid-trial,
the MLflow server restarted mid-flow. Figures (runs, duplicates, recovery times) are printed for the notes."""

from __future__ import annotations

import os
import signal
import time
from collections import Counter

import pytest

from tasks.services import alive, status, up
from tests.flows.conftest import TINY_TRANSFER
from tests.services.conftest import rest, runs_of, stack_env, tiangou

pytestmark = [pytest.mark.server, pytest.mark.slow]

SYN = ["bo.objective=synthetic", "bo.gp.fit=false", "bo.workers=2"]


def _sets(items: list[str]) -> list[str]:
    return [a for s in items for a in ("--set", s)]


def _finish(procs: dict, timeout: float = 1200) -> dict[str, str]:
    outs = {}
    deadline = time.monotonic() + timeout
    for name, p in procs.items():
        out, _ = p.communicate(timeout=max(1.0, deadline - time.monotonic()))
        outs[name] = out
        assert p.returncode == 0, f"{name} exited {p.returncode}:\n{out[-4000:]}"
    return outs


def test_the_stack_is_up_and_bound_to_loopback(stack):
    info = status(stack["config"])
    assert all(info[name]["running"] for name in info if name != "env"), info
    base = stack["config"].mlflow_uri
    assert rest(base, "/api/2.0/mlflow/experiments/search", {"max_results": 5}) is not None
    assert rest(stack["config"].prefect_api.rsplit("/api", 1)[0], "/api/health") is True
    from distributed import Client

    with Client(stack["config"].dask_address, timeout=10) as c:
        workers = c.scheduler_info(n_workers=-1)["workers"]
    assert len(workers) == 2 and all(w.startswith("tcp://127.0.0.1:") for w in workers)


def test_concurrent_flows_and_a_study_on_one_store(stack):
    """Two identical transfer flows, a third with another training seed, and a BO study on the two Dask workers,
    all at once: every run recorded once, identical stages computed once, nothing corrupt."""
    env = stack_env(stack)
    base = stack["config"].mlflow_uri
    same = _sets(TINY_TRANSFER)
    other = _sets([*TINY_TRANSFER, "train.seed=7"])
    t0 = time.monotonic()
    procs = {"a1": tiangou(["run", "transfer", "--preset", "quick", *same], env),
             "a2": tiangou(["run", "transfer", "--preset", "quick", *same], env),
             "b": tiangou(["run", "transfer", "--preset", "quick", *other], env),
             "bo": tiangou(["bo", "--trials", "6", *_sets([*SYN, "bo.study=concurrent"])], env)}
    outs = _finish(procs)
    wall = time.monotonic() - t0

    runs = runs_of(base, "tiangou-transfer")
    parents = [r for r in runs if "mlflow.parentRunId" not in r["tags"]]
    assert len(parents) == 3 and all(r["info"]["status"] == "FINISHED" for r in parents)
    assert all(r["info"]["status"] == "FINISHED" for r in runs), Counter(r["info"]["status"] for r in runs)
    # a stage computed (not a "(cached)" pointer) appears once per distinct configuration
    computed = Counter(r["tags"].get("stage") for r in runs
                       if r["tags"].get("cached") != "true" and "stage" in r["tags"]
                       and r["tags"].get("mlflow.parentRunId") in {p["info"]["run_id"] for p in parents})
    cells = Counter((r["tags"].get("gait"), r["tags"].get("variant")) for r in runs
                    if r["tags"].get("stage") == "retarget" and r["tags"].get("gait"))
    assert cells and max(cells.values()) == 1, cells  # each ablation cell retargeted once, by one of the flows
    trains = [r for r in runs if r["info"]["run_name"] == "train"]
    assert len(trains) == 2, [r["info"]["run_name"] for r in trains]  # a's configuration once, b's once
    for r in trains:  # artifacts readable: the learning curve of each training parses
        listing = rest(base, f"/api/2.0/mlflow/artifacts/list?run_id={r['info']['run_id']}")
        assert any(f["path"] == "learning_curve.json" for f in listing.get("files", []))
    import urllib.parse

    query = urllib.parse.quote("name='tiangou-policy'")
    versions = rest(base, f"/api/2.0/mlflow/model-versions/search?filter={query}&max_results=100")["model_versions"]
    assert len(versions) == 2, [v["version"] for v in versions]  # a's export once (a1 or a2), b's once

    bo_runs = runs_of(base, "tiangou-bo")
    study = next(r for r in bo_runs if r["info"]["run_name"].startswith("study:concurrent:"))
    assert study["info"]["status"] == "FINISHED"
    trials = Counter(r["tags"].get("bo.trial") for r in bo_runs
                     if r["tags"].get("mlflow.parentRunId") == study["info"]["run_id"])
    assert len(trials) == 6 and set(trials.values()) == {1}, trials  # six trials, none recorded twice
    summary = next((line for line in outs["bo"].splitlines() if line.startswith("trials:")), "")
    print(f"\n[stack] 3 transfer flows + a 6-trial BO study at once: {wall:.1f} s; transfer runs {len(runs)} "
          f"({len(parents)} parents), computed stages {dict(computed)}, cells {len(cells)} each once, trainings "
          f"{len(trains)}, registered versions {len(versions)}, BO trial runs {sum(trials.values())} for {len(trials)} trials; summary {summary}")


def _worker_processing(address: str, timeout: float = 120.0) -> tuple[str, int]:
    """(address, pid) of a Dask worker that is running a task, waiting up to ``timeout``."""
    from distributed import Client

    deadline = time.monotonic() + timeout
    with Client(address, timeout=10) as c:
        while time.monotonic() < deadline:
            busy = {w: tasks for w, tasks in c.processing().items() if tasks}
            if busy:
                w = sorted(busy)[0]
                return w, c.run(os.getpid, workers=[w])[w]
            time.sleep(0.2)
    raise AssertionError("no Dask worker picked up a trial")


def test_a_worker_killed_mid_trial_loses_nothing(stack):
    """SIGKILL the Dask worker running a BO trial: the trial comes back and completes, nothing lost or doubled."""
    env = stack_env(stack)
    from tiangou.bo import Study

    sets = [*SYN, "bo.study=killed-worker", "bo.synthetic.work_s=4.0", "bo.synthetic.divergence=false"]
    proc = tiangou(["bo", "--trials", "4", *_sets(sets)], env)
    worker, pid = _worker_processing(stack["config"].dask_address)
    t_kill = time.monotonic()
    os.kill(pid, signal.SIGKILL)
    out, _ = proc.communicate(timeout=900)
    recovered = time.monotonic() - t_kill
    assert proc.returncode == 0, out[-4000:]
    study_files = list((stack["home"] / "bo").glob("killed-worker-*.json"))
    assert len(study_files) == 1
    study = Study.load(study_files[0])
    ids = [t.id for t in study.trials]
    assert len(ids) == 4 and len(set(ids)) == 4, ids  # each trial once in the study
    assert [t.status for t in study.trials] == ["complete"] * 4, [(t.id, t.status, t.error) for t in study.trials]
    runs = runs_of(stack["config"].mlflow_uri, "tiangou-bo")
    parent = next(r for r in runs if r["info"]["run_name"].startswith("study:killed-worker:"))
    mine = [r for r in runs if r["tags"].get("mlflow.parentRunId") == parent["info"]["run_id"]]
    finished = Counter(r["tags"].get("bo.trial") for r in mine if r["info"]["status"] == "FINISHED")
    assert len(finished) == 4 and set(finished.values()) == {1}, finished  # one finished run per trial
    others = Counter(r["info"]["status"] for r in mine if r["info"]["status"] != "FINISHED")
    print(f"\n[stack] SIGKILL of Dask worker {worker} (pid {pid}) mid-trial: study finished {recovered:.1f} s "
          f"later; trials {sorted(ids)} all complete; finished trial runs {sum(finished.values())}, other runs "
          f"(the killed attempt) {dict(others)}")


def test_the_mlflow_server_restarted_mid_flow(stack):
    """The MLflow server stopped for a few seconds in the middle of a flow: its tracking calls retry, it finishes."""
    from tasks.services import Stack, stop_pid

    cfg = stack["config"]
    env = stack_env(stack)
    before = {r["info"]["run_id"] for r in runs_of(cfg.mlflow_uri, "tiangou-transfer")}
    proc = tiangou(["run", "transfer", "--preset", "quick", *_sets([*TINY_TRANSFER, "train.seed=11"])], env)
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline:  # wait for the flow's parent run: the flow is under way
        if {r["info"]["run_id"] for r in runs_of(cfg.mlflow_uri, "tiangou-transfer")} - before:
            break
        time.sleep(0.5)
    else:
        raise AssertionError("the flow made no run")
    pid = Stack.load(cfg).pids["mlflow"]
    t_stop = time.monotonic()
    stop_pid(pid)
    assert not alive(pid)
    time.sleep(5.0)
    up(cfg, only=["mlflow"], echo=lambda m: None)
    back = time.monotonic() - t_stop
    out, _ = proc.communicate(timeout=900)
    finished = time.monotonic() - t_stop
    assert proc.returncode == 0, out[-4000:]
    new = [r for r in runs_of(cfg.mlflow_uri, "tiangou-transfer") if r["info"]["run_id"] not in before]
    parents = [r for r in new if "mlflow.parentRunId" not in r["tags"]]
    assert len(parents) == 1 and parents[0]["info"]["status"] == "FINISHED"
    assert all(r["info"]["status"] == "FINISHED" for r in new), Counter(r["info"]["status"] for r in new)
    retries = out.count("Retrying (")  # urllib3's warning for each retried tracking call
    print(f"\n[stack] MLflow server down {back:.1f} s mid-flow (stopped, 5 s, restarted): the flow finished "
          f"{finished:.1f} s after the stop; {len(new)} runs, all FINISHED; retried tracking calls logged: {retries}")


def test_workers_running_edited_code_are_refused(stack):
    """A long-lived Dask worker keeps the platform code it imported: after an edit, flows refuse it by name."""
    import importlib

    from distributed import Client

    from tasks.dask_setup import check_worker_code
    from tiangou.errors import ConfigError
    from tiangou.paths import PROJECT_ROOT

    address = stack["config"].dask_address
    with Client(address, timeout=30) as client:  # as a BO trial does
        client.run(importlib.import_module, "tasks.bo")
    check_worker_code(address)  # code unchanged since the workers imported it
    module = PROJECT_ROOT / "tasks" / "bo.py"
    before = module.stat()
    try:
        os.utime(module, None)  # "edited" now, after the workers started (content untouched)
        with pytest.raises(ConfigError, match=r"edited since they started .*tasks\.bo"):
            check_worker_code(address)
        proc = tiangou(["bo", "--trials", "2", *_sets([*SYN, "bo.study=stale"])], stack_env(stack))
        out, _ = proc.communicate(timeout=300)
        assert proc.returncode == 2, out[-3000:]
        assert "edited since they started" in " ".join(out.split()) and "Traceback" not in out  # rich wraps lines
    finally:
        os.utime(module, ns=(before.st_atime_ns, before.st_mtime_ns))
    check_worker_code(address)


def test_concurrent_registry_writes_on_one_version(stack, tmp_path, monkeypatch):
    """Flows that finish together tag the same model version at once (the evaluate stage of two identical
    flows): every write lands, none fails the flow, the value is the one written."""
    from concurrent.futures import ThreadPoolExecutor

    from mlflow import MlflowClient

    from tasks.tracking import registry_write

    monkeypatch.setenv("MLFLOW_TRACKING_URI", stack["config"].mlflow_uri)
    c = MlflowClient(tracking_uri=stack["config"].mlflow_uri)
    name = f"race-{os.getpid()}-{time.monotonic_ns()}"
    c.create_registered_model(name)
    (tmp_path / "model").mkdir()
    (tmp_path / "model" / "weights.txt").write_text("0")
    run = c.create_run(c.create_experiment(name))
    c.log_artifacts(run.info.run_id, str(tmp_path / "model"), "model")
    mv = c.create_model_version(name, f"{run.info.artifact_uri}/model", run_id=run.info.run_id)

    def write(i: int) -> None:
        registry_write("set_model_version_tag", name, mv.version, f"evaluate.k{i % 3}", "same")
        registry_write("set_registered_model_alias", name, "champion", mv.version)

    with ThreadPoolExecutor(12) as pool:
        list(pool.map(write, range(36)))
    tags = c.get_model_version(name, mv.version).tags
    assert {k: tags[k] for k in ("evaluate.k0", "evaluate.k1", "evaluate.k2")} == dict.fromkeys(
        ("evaluate.k0", "evaluate.k1", "evaluate.k2"), "same")
    assert c.get_model_version_by_alias(name, "champion").version == mv.version
    with pytest.raises(Exception, match="(?i)not found|does not exist|RESOURCE_DOES_NOT_EXIST"):
        registry_write("set_model_version_tag", name + "-missing", "1", "k", "v", attempts=2)
