"""`tiangou evaluate`: registered versions evaluated in MLflow, the champion chosen by measurement, deploy defaults to it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.evaluate.conftest import TINY_EVALUATE, register_bundle

BIN = Path(sys.executable).parent
#: no mobility and robustness walks: the flow's own logic is under test here (the suite has its own tests)
FLOW_EVALUATE = [*TINY_EVALUATE, "evaluate.mobility.enabled=false", "evaluate.robustness.enabled=false"]


@pytest.fixture(scope="module")
def versions(trained_bundle, untrained_bundle, tmp_path_factory):
    root = tmp_path_factory.mktemp("versions")
    return {"trained": register_bundle(trained_bundle, root / "trained")["version"],
            "untrained": register_bundle(untrained_bundle, root / "untrained")["version"]}


def _artifacts(run_id: str) -> set[str]:
    from tasks.tracking import client

    c = client()
    out = set()
    for top in c.list_artifacts(run_id):
        if top.is_dir:
            out |= {f.path for f in c.list_artifacts(run_id, top.path)}
        else:
            out.add(top.path)
    return out


def test_champion_moves_only_to_a_better_policy(versions, tmp_path, monkeypatch):
    from flows.evaluate import evaluate_flow
    from tasks.tracking import client

    c = client()
    first = evaluate_flow(None, FLOW_EVALUATE, version=int(versions["trained"]), report=str(tmp_path / "r.html"))
    assert first["comparison"]["decision"] == "promoted"  # no champion yet: the first evaluated policy becomes it
    assert str(c.get_model_version_by_alias("tiangou-policy", "champion").version) == str(versions["trained"])
    run = c.get_run(first["candidate"]["mlflow_run_id"])
    assert run.info.status == "FINISHED" and run.data.tags["mlflow.parentRunId"] == first["parent_run_id"]
    assert run.data.metrics["evaluate.survival"] == first["candidate"]["key"]["survival"]
    assert "| measure |" in run.data.tags["mlflow.note.content"]  # the summary table is the run's description
    arts = _artifacts(run.info.run_id)
    assert {"report.html", "comparison.json", "figures/fig12_forward_tracking.png", "figures/fig14_fr_hip.png",
            "tables/summary.parquet", "tables/traces.parquet", "videos/sequence.webm", "videos/sequence.png"} <= arts, arts
    assert first["candidate"]["videos"] and all(v in arts for v in first["candidate"]["videos"])
    assert (tmp_path / "r.html").read_text().count("data:video/webm;base64,") == len(first["candidate"]["videos"])
    assert (tmp_path / "r.html").read_text().count("data:image/png;base64,") >= 4

    second = evaluate_flow(None, FLOW_EVALUATE, version=int(versions["untrained"]))
    cmp = second["comparison"]
    assert cmp["decision"] == "kept" and cmp["champion_after"] == f"v{versions['trained']}", cmp
    assert cmp["candidate_tracking_error"] > cmp["champion_tracking_error"]
    assert str(c.get_model_version_by_alias("tiangou-policy", "champion").version) == str(versions["trained"])
    cand = c.get_run(second["candidate"]["mlflow_run_id"])
    assert cand.data.tags["champion.decision"] == "kept"
    # the champion's own evaluation (same settings, same bundle) came from the cache: one run for it, not two
    champ_runs = c.search_runs([cand.info.experiment_id], f"tags.label = 'champion' and tags.bundle_sha256 = "
                                                          f"'{first['candidate']['bundle_sha256']}'")
    assert len(champ_runs) <= 1
    mv = c.get_model_version("tiangou-policy", str(versions["untrained"]))
    assert float(mv.tags["evaluate.tracking_error"]) == pytest.approx(cmp["candidate_tracking_error"], abs=1e-4)

    # deploy now defaults to the champion
    from flows.deploy import deploy_in_process
    from tests.deploy.conftest import KEY
    from tiangou.config import load_config
    from tiangou.deploy.lockstep import Lockstep

    monkeypatch.setenv("TIANGOU_DEPLOY_KEY", KEY.hex())
    ls = Lockstep(load_config().deploy, KEY)
    try:
        out = deploy_in_process(ls.lc, ls.pump)
        assert out["policy_id"] == f"tiangou-policy/{versions['trained']}"
    finally:
        ls.close()


def test_cli_evaluate_writes_the_report_and_bad_versions_are_clear(versions, tmp_path):
    sets = [a for o in FLOW_EVALUATE for a in ("--set", o)]
    report = tmp_path / "out" / "report.html"
    done = subprocess.run([str(BIN / "tiangou"), "evaluate", "--version", str(versions["trained"]), "--report", str(report),
                           *sets], capture_output=True, text=True, timeout=600, env=dict(os.environ, COLUMNS="200"))
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert report.exists() and "Summary beside the paper" in report.read_text()
    assert "sequence survival" in done.stdout and "champion:" in done.stdout
    bad = subprocess.run([str(BIN / "tiangou"), "evaluate", "--version", "999"], capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2
    assert "has no version 999" in bad.stderr and "Traceback" not in bad.stderr + bad.stdout


def test_evaluate_over_udp_multicast_through_the_agent(versions, netns, tmp_path):
    """`tiangou evaluate --lcm`: the agent and the simulated robot talk over real UDP multicast, in real time."""
    from tests.deploy.test_end_to_end import _namespace_env

    sets = [a for o in [*FLOW_EVALUATE, "evaluate.go1=false", "evaluate.compare_with=null",
                        "evaluate.sequence=[{name: forward, seconds: 1.0, vx: 0.9}, {name: stand, seconds: 0.5}]"]
            for a in ("--set", o)]
    done = subprocess.run(["ip", "netns", "exec", netns, str(BIN / "tiangou"), "evaluate", "--version",
                           str(versions["trained"]), "--lcm", *sets], capture_output=True, text=True, timeout=300,
                          env=_namespace_env(tmp_path, COLUMNS="200"))
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "sequence survival (Tiangou)" in done.stdout
    from tasks.tracking import client

    runs = client().search_runs([client().get_experiment_by_name("tiangou-evaluate").experiment_id],
                                "params.evaluate.transport = 'lcm'")
    assert runs and runs[0].info.status == "FINISHED"
