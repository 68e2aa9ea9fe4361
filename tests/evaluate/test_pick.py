"""tiangou.evaluate.pick: which checkpoints are walked, the order the rules rank them in, a broken checkpoint
as a row and never the pick (the walk itself is ``evaluate_bundle``, tested in test_suite.py; the pick stage
of the transfer flow, walking real checkpoints, in tests/flows/test_transfer_flow.py)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from pydantic import ValidationError

from tiangou.config import load_config
from tiangou.errors import ConfigError
from tiangou.evaluate.pick import (
    PickConfig,
    checkpoints,
    pick_checkpoint,
    rank_key,
    row_of,
    sequence_only,
)


def _run(tmp_path: Path, its: list[int]) -> Path:
    for i in its:
        (tmp_path / f"model_{i}.pt").write_bytes(b"")
    (tmp_path / "model_best.pt").write_bytes(b"")  # not an iteration: ignored
    return tmp_path


def test_every_nth_from_a_start_and_always_the_last(tmp_path):
    run = _run(tmp_path, [0, 20, 40, 60, 80, 90])
    assert [i for i, _ in checkpoints(run, 40, 20)] == [40, 80, 90]
    assert [i for i, _ in checkpoints(run, 1, 0)] == [0, 20, 40, 60, 80, 90]
    assert [i for i, _ in checkpoints(run, 1, 0, [60, 20])] == [60, 20]


def test_missing_checkpoints_are_named(tmp_path):
    run = _run(tmp_path, [0, 20])
    with pytest.raises(ConfigError, match=r"iteration\(s\) \[40\]; found \[0, 20\]"):
        checkpoints(run, 1, 0, [40])
    with pytest.raises(ConfigError, match="no model_<iteration>.pt"):
        checkpoints(tmp_path / "empty", 1, 0)


def test_champion_rule_puts_survival_first_and_tracked_rule_the_segments():
    falls_tracks = {"iteration": 1, "survival": 0.4, "tracking_error": 0.1, "tracked": 3}
    walks_stands = {"iteration": 2, "survival": 1.0, "tracking_error": 0.8, "tracked": 1}
    walks_better = {"iteration": 3, "survival": 1.0, "tracking_error": 0.5, "tracked": 1}
    broken = {"iteration": 4, "error": "RuntimeError: bad"}
    rows = [falls_tracks, walks_stands, walks_better, broken]
    assert max(rows, key=rank_key("champion"))["iteration"] == 3
    assert max(rows, key=rank_key("tracked"))["iteration"] == 1
    with pytest.raises(ConfigError, match="pick rule 'best'"):
        rank_key("best")


def test_all_sims_rule_ranks_by_the_worst_simulator():
    # best in PyBullet, but it sinks in MuJoCo; the other tracks a little worse in both
    one_sim = {"iteration": 1, "survival": 1.0, "tracking_error": 0.06, "tracked": 4,
               "mujoco.survival": 1.0, "mujoco.tracking_error": 0.66}
    both = {"iteration": 2, "survival": 1.0, "tracking_error": 0.16, "tracked": 4,
            "mujoco.survival": 1.0, "mujoco.tracking_error": 0.14}
    falls_in_mujoco = {"iteration": 3, "survival": 1.0, "tracking_error": 0.05, "tracked": 4,
                       "mujoco.survival": 0.5, "mujoco.tracking_error": 0.05}
    load = {"iteration": 4, "survival": 1.0, "tracking_error": 0.3, "tracked": 4, "load.survival": 0.0,
            "mujoco.survival": 1.0, "mujoco.tracking_error": 0.3}  # a loaded walk's fall is not a simulator's
    rows = [one_sim, both, falls_in_mujoco, load]
    assert max(rows, key=rank_key("champion"))["iteration"] == 3
    assert max(rows, key=rank_key("all_sims"))["iteration"] == 2


def test_load_rule_puts_the_loaded_walk_first():
    carries = {"iteration": 1, "survival": 0.9, "tracking_error": 0.4, "tracked": 2, "load.survival": 1.0,
               "load.peak_mps": 0.3}
    carries_faster = {**carries, "iteration": 2, "load.peak_mps": 0.6}
    drops_it = {"iteration": 3, "survival": 1.0, "tracking_error": 0.1, "tracked": 4, "load.survival": 0.2,
                "load.peak_mps": 0.9}
    not_walked = {"iteration": 4, "survival": 1.0, "tracking_error": 0.1, "tracked": 4}  # mobility off
    rows = [carries, carries_faster, drops_it, not_walked]
    assert max(rows, key=rank_key("load"))["iteration"] == 2
    assert max(rows, key=rank_key("champion"))["iteration"] in (3, 4)


def test_switches_rule_puts_the_held_switches_after_survival_in_every_simulator():
    tracks = {"iteration": 1, "survival": 1.0, "tracking_error": 0.1, "tracked": 4, "switches_held": 0.33,
              "mujoco.survival": 1.0, "mujoco.tracking_error": 0.12}
    switches = {"iteration": 2, "survival": 1.0, "tracking_error": 0.2, "tracked": 4, "switches_held": 0.83,
                "mujoco.survival": 1.0, "mujoco.tracking_error": 0.22}
    switches_falls = {"iteration": 3, "survival": 1.0, "tracking_error": 0.2, "tracked": 4, "switches_held": 1.0,
                      "mujoco.survival": 0.6, "mujoco.tracking_error": 0.2}
    same_held_worse = {**switches, "iteration": 4, "mujoco.tracking_error": 0.3}
    rows = [tracks, switches, switches_falls, same_held_worse]
    assert max(rows, key=rank_key("switches"))["iteration"] == 2
    assert max(rows, key=rank_key("all_sims"))["iteration"] == 1


class _Ev:
    def __init__(self, survival: float, error: float, mujoco: tuple[float, float] | None = None):
        self.key = {"survival": survival, "tracking_error": error}
        self.tables = {"tracking": pd.DataFrame([{"robot": "tiangou", "segment": "forward", "tracked": True,
                                                  "achieved": 0.8},
                                                 {"robot": "go1", "segment": "forward", "tracked": True,
                                                  "achieved": 0.9}])}
        if mujoco:
            self.tables["sim_to_sim"] = pd.DataFrame([
                {"simulator": "pybullet", "role": "evaluation", "survival": survival, "tracking_error": error},
                {"simulator": "mujoco", "role": "cross-check", "survival": mujoco[0], "tracking_error": mujoco[1]}])


def test_a_row_carries_the_mobility_walks_and_the_cross_check():
    ev = _Ev(1.0, 0.2, mujoco=(0.7, 0.4))
    ev.tables["mobility"] = pd.DataFrame([{"walk": "load", "survival": 0.5, "peak_mps": 0.61},
                                          {"walk": "turn", "survival": 1.0}])
    row = row_of(7, ev)
    assert row["load.survival"] == 0.5 and row["load.peak_mps"] == 0.61 and row["turn.survival"] == 1.0
    assert "turn.peak_mps" not in row and row["forward"] == 0.8 and row["tracked"] == 1 and row["segments"] == 1
    assert row["mujoco.survival"] == 0.7 and row["mujoco.tracking_error"] == 0.4 and "pybullet.survival" not in row
    assert "switches_held" not in row  # the switch walks were off
    ev.key["switches_held"] = 0.5
    assert row_of(7, ev)["switches_held"] == 0.5


def test_a_broken_checkpoint_is_a_row_and_never_the_pick(tmp_path):
    evs = {0: _Ev(1.0, 0.9, (1.0, 0.9)), 10: _Ev(1.0, 0.2, (1.0, 0.3)), 20: None}

    def walk(it, path, out_dir):
        if evs[it] is None:
            raise RuntimeError(f"cannot load {path.name}")
        return out_dir / "deploy_bundle.zip", evs[it]

    seen = []
    out = pick_checkpoint([(i, tmp_path / f"model_{i}.pt") for i in evs], walk, tmp_path, "all_sims", on_row=seen.append)
    assert out.iteration == 10 and out.checkpoint == tmp_path / "model_10.pt"
    assert out.bundle == tmp_path / "10" / "deploy_bundle.zip"
    assert [r["iteration"] for r in out.rows] == [0, 10, 20] and seen == out.rows
    assert out.rows[2]["error"] == "RuntimeError: cannot load model_20.pt" and "survival" not in out.rows[2]

    evs = {5: None, 15: None}
    with pytest.raises(ConfigError, match="no checkpoint could be walked: 5: RuntimeError: cannot load model_5.pt"):
        pick_checkpoint([(i, tmp_path / f"model_{i}.pt") for i in evs], walk, tmp_path)


def test_sequence_only_turns_off_every_other_walk():
    ecfg = load_config().evaluate
    assert ecfg.go1 and ecfg.mobility.enabled and ecfg.robustness.enabled
    seq = sequence_only(ecfg, ["mujoco"])
    assert not (seq.go1 or seq.mobility.enabled or seq.robustness.enabled or seq.video.enabled)
    assert seq.cross_check == ["mujoco"] and seq.sequence == ecfg.sequence
    assert ecfg.go1 and ecfg.mobility.enabled  # the original is left as it was
    assert sequence_only(ecfg).cross_check == []
    assert not seq.switches.enabled
    walked = sequence_only(ecfg, ["mujoco"], switches=2)  # the pick's switches rule walks them, fewer
    assert walked.switches.enabled and walked.switches.count == 2 and walked.switches.pairs == ecfg.switches.pairs
    assert not (walked.go1 or walked.mobility.enabled or walked.robustness.enabled or walked.video.enabled)


def test_pick_config_is_validated_and_named():
    import flows  # noqa: F401 - registers the transfer section

    cfg = load_config(overrides=["transfer.pick.enabled=true", "transfer.pick.every=40"])
    assert cfg.transfer.pick.enabled and cfg.transfer.pick.every == 40 and cfg.transfer.pick.rule == "all_sims"
    with pytest.raises(ValidationError, match="all_sims needs at least one cross_check"):
        PickConfig(rule="all_sims", cross_check=[])
    with pytest.raises(ConfigError, match="pick"):
        load_config(overrides=["transfer.pick.rule=fastest"])
    with pytest.raises(ValidationError, match="rule switches needs switches > 0"):
        PickConfig(rule="switches")
    cfg = load_config(overrides=["transfer.pick.rule=switches", "transfer.pick.switches=2"])
    assert cfg.transfer.pick.rule == "switches" and cfg.transfer.pick.switches == 2
    with pytest.raises(ConfigError, match="pick"):
        load_config(overrides=["transfer.pick.every=0"])
