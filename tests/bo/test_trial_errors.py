"""Only a verdict on a configuration is a failed trial; a bug stops the study, which then resumes.

The bo flow with the synthetic objective (trials on Prefect's thread pool in this process, so a
monkeypatched objective is the one the trials call), a real MLflow store and Prefect's ephemeral
server, as in ``test_flow.py``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tiangou.errors import ConfigError, TrainingDiverged

SYN = ["bo.objective=synthetic", "bo.gp.fit=false", "bo.synthetic.divergence=false"]


def _study_file(overrides):
    from flows.bo import study_path, trial_settings
    from tiangou.bo import SearchSpace
    from tiangou.config import load_config

    cfg = load_config(None, overrides)
    return study_path(cfg, trial_settings(cfg, SearchSpace.from_yaml(cfg.bo.space)))


def _objective_calling(monkeypatch, script):
    """Make the synthetic objective's n-th call (0-based) do ``script[n]`` when given, else its real thing."""
    import tiangou.bo.synthetic as syn

    real = syn.SyntheticObjective.__call__
    calls = []

    def patched(self, config, rng=None):
        n = len(calls)
        calls.append(config)
        if n in script:
            return script[n]()
        return real(self, config, rng)

    monkeypatch.setattr(syn.SyntheticObjective, "__call__", patched)
    return calls


def _zero_division():
    return 1 / 0  # the bug


def test_a_bug_stops_the_study_keeps_it_and_a_resume_continues(monkeypatch):
    from flows.bo import run_bo
    from tasks.tracking import client, flow_experiment

    overrides = [*SYN, "bo.study=bug", "bo.trials=6"]
    path = _study_file(overrides)
    _objective_calling(monkeypatch, {3: _zero_division})
    with pytest.raises(ZeroDivisionError):
        run_bo(None, overrides)

    # the study so far is on disk: three complete trials; the crashed one pending, with its traceback
    trials = json.loads(path.read_text())["trials"]
    assert [t["status"] for t in trials] == ["complete"] * 3 + ["pending"]
    error = trials[3]["error"]
    assert error.startswith("crashed (rerun on resume): ZeroDivisionError: division by zero")
    assert "Traceback" in error and "_zero_division" in error and "bo trial 3" in error
    # and on the study's MLflow run, which ended FAILED
    c = client()
    exp = c.get_experiment_by_name(flow_experiment("bo"))
    [parent] = c.search_runs([exp.experiment_id], filter_string=f"tags.`bo.study_path` = '{path}'")
    assert parent.info.status == "FAILED"
    assert parent.data.tags["bo.crash"].startswith("trial 3: ZeroDivisionError")
    assert parent.data.tags["error"].startswith("ZeroDivisionError")
    assert [a.path for a in c.list_artifacts(parent.info.run_id, "crash")] == ["crash/trial-003.txt"]

    # fixed: the same command resumes; the crashed trial runs first, the completed ones never rerun
    monkeypatch.undo()
    out = run_bo(None, overrides)
    assert (out["trials"], out["complete"], out["failed"]) == (6, 6, 0)
    after = json.loads(path.read_text())["trials"]
    assert after[:3] == trials[:3]
    assert after[3]["config"] == trials[3]["config"] and after[3]["status"] == "complete" and after[3]["error"] == ""


def test_a_diverged_trial_is_a_failed_trial_and_the_study_goes_on(monkeypatch):
    from flows.bo import run_bo

    overrides = [*SYN, "bo.study=diverged", "bo.trials=5"]
    _objective_calling(monkeypatch, {1: lambda: float("nan"),
                                     2: lambda: (_ for _ in ()).throw(TrainingDiverged("NaN in actions at iteration 0"))})
    out = run_bo(None, overrides)
    assert (out["trials"], out["complete"], out["failed"]) == (5, 3, 2)
    trials = json.loads(_study_file(overrides).read_text())["trials"]
    assert [t["status"] for t in trials] == ["complete", "failed", "failed", "complete", "complete"]
    assert trials[1]["error"] == "non-finite return"
    assert trials[2]["error"] == "TrainingDiverged: NaN in actions at iteration 0"


def test_an_unknown_objective_is_a_config_error_before_anything_runs():
    from flows.bo import run_bo

    overrides = ["bo.objective=bogus", "bo.study=bogus"]
    with pytest.raises(ConfigError, match=r"bo.objective: unknown objective 'bogus' \(known: train, synthetic\)"):
        run_bo(None, overrides)
    assert not _study_file(overrides).exists()


def _bad_space(tmp_path: Path) -> Path:
    path = tmp_path / "bad_space.yaml"
    path.write_text("factors:\n  - {name: learning_rate, kind: log, values: [1.0e-4, 5.0e-4]}\n"
                    "  - {name: momentum, kind: ordinal, values: [0.9, 0.99]}\n")
    return path


def test_a_search_space_key_without_a_ppo_field_is_a_config_error(tmp_path):
    from flows.bo import check_study_config
    from tasks.bo import ppo_overrides
    from tiangou.bo import SearchSpace
    from tiangou.config import load_config

    space_file = _bad_space(tmp_path)
    cfg = load_config(None, [f"bo.space={space_file}"])
    with pytest.raises(ConfigError) as err:
        check_study_config(cfg, SearchSpace.from_yaml(space_file))
    message = str(err.value)
    assert str(space_file) in message and "momentum" in message and "known: activation, actor_hidden" in message
    with pytest.raises(ConfigError, match="momentum"):
        ppo_overrides({"momentum": 0.9})  # inside a trial it stops the study as well


def test_cli_prints_a_bad_search_space_without_a_traceback(tmp_path):
    space_file = _bad_space(tmp_path)
    out = subprocess.run([sys.executable, "-m", "flows.cli", "bo", "--trials", "1", "--objective", "train",
                          "--set", f"bo.space={space_file}"], capture_output=True, text=True,
                         env={**os.environ, "COLUMNS": "400"}, timeout=300)  # wide: rich wraps no path
    assert out.returncode == 2, out.stdout + out.stderr
    assert "momentum" in out.stderr and str(space_file) in out.stderr
    assert "Traceback" not in out.stdout + out.stderr
