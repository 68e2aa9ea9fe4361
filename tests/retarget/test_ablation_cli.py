"""`tiangou ablation` on a subset of the gaits: claims it cannot measure read "n/a (not in this run)" everywhere
(CLI, Markdown, CSV, the MLflow description) and the command exits 0 without a traceback."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from tiangou.motion.clip import MotionClip
from tiangou.retarget.reference_gait import reference_gait
from tiangou.retarget.reproduction import NOT_IN_RUN, read_reproduction


@pytest.fixture(scope="module")
def trot_pace_file(tmp_path_factory, go1):
    """A Go1 clip with a Trot and a Pace section (no turns: the turn claim cannot be measured on it)."""
    a = reference_gait(go1, "Trot", seconds=0.6, rate=50.0, vx=0.4, stance_drift=(0.05, 0.0))
    b = reference_gait(go1, "Pace", seconds=0.6, rate=50.0, vx=0.4, stance_drift=(0.05, 0.0))
    clip = MotionClip(np.concatenate([a.t, b.t + a.t[-1] + 0.02]), np.concatenate([a.root_pos, b.root_pos]),
                      np.concatenate([a.root_quat, b.root_quat]), np.concatenate([a.q, b.q]),
                      np.concatenate([a.foot_pos, b.foot_pos]), np.concatenate([a.contacts, b.contacts]),
                      np.concatenate([a.gait, b.gait]), "go1")
    assert clip.gaits == ["Trot", "Pace"]
    return clip.save(tmp_path_factory.mktemp("src") / "go1_trot_pace.parquet")


def _ablation(source, out, *gait_args: str) -> subprocess.CompletedProcess:
    # a wide console, so rich prints each cell on one line
    env = {**os.environ, "COLUMNS": "400"}
    return subprocess.run([sys.executable, "-m", "flows.cli", "ablation", *gait_args, "--variants", "ik,car,car-cc",
                           "--out", str(out), "--set", f"retarget.ablation.source={source}"],
                          capture_output=True, text=True, env=env, timeout=600)


@pytest.mark.parametrize("gaits", [["Trot"], ["Trot", "Pace"]], ids=["one-gait", "trot-pace"])
def test_ablation_cli_on_a_subset_of_gaits_prints_na_cells(trot_pace_file, tmp_path, gaits):
    from mlflow import MlflowClient

    out = tmp_path / "out"
    res = _ablation(trot_pace_file, out, *[a for g in gaits for a in ("--gaits", g)])
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert "Traceback" not in res.stderr and "NotRenderableError" not in res.stderr
    assert "Reproduction of §IV-A" in res.stdout
    # JL was not run: its claim's cell is n/a in the printed table, its status too
    jl = next(line for line in res.stdout.splitlines() if "JL removed" in line)
    assert jl.count(NOT_IN_RUN) == 2
    # the CSV keeps the text (pandas' defaults included), the Markdown and the MLflow description say it too
    plain = pd.read_csv(out / "reproduction.csv").set_index("claim")
    verdict = [c for c in plain.columns if c.endswith(" verdict")]
    assert len(verdict) == 1
    assert plain.loc["jl_joint_vel", verdict[0]] == NOT_IN_RUN and plain.loc["rs_slip_turns", "status"] == NOT_IN_RUN
    assert np.isnan(plain.loc["rs_slip_turns", verdict[0][: -len(" verdict")] + " [%]"])
    assert all(isinstance(v, str) for v in plain[verdict[0]]) and all(isinstance(v, str) for v in plain["status"])
    table = read_reproduction(out / "reproduction.csv").set_index("claim")
    # Pace is run or not: the CC slip claim (measured on Pace) is measured or n/a accordingly
    assert (table.loc["cc_slip", verdict[0]] == NOT_IN_RUN) == ("Pace" not in gaits)
    assert table.loc["cc_error", verdict[0]] != NOT_IN_RUN  # Trot is run
    md = (out / "reproduction.md").read_text()
    assert md.count(NOT_IN_RUN) >= 2 * 4 and "nan" not in md
    run_id = re.search(r"MLflow parent run: (\w+)", res.stdout).group(1)
    # the store the CLI wrote to (the one its environment names), not whatever this process last used
    note = MlflowClient(os.environ["MLFLOW_TRACKING_URI"]).get_run(run_id).data.tags["mlflow.note.content"]
    assert "### Reproduction of §IV-A" in note and NOT_IN_RUN in note
