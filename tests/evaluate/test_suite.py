"""The evaluation library: walks through the robot agent, figures, the report; trained told from untrained."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tiangou.config import load_config
from tiangou.errors import ConfigError
from tiangou.evaluate.config import CommandSegment


@pytest.fixture(scope="module")
def evaluations(trained_bundle, untrained_bundle, tiny_cfg):
    from tiangou.evaluate.suite import evaluate_bundle

    return {name: evaluate_bundle(b, tiny_cfg) for name, b in (("trained", trained_bundle), ("untrained", untrained_bundle))}


def test_trained_policy_tracks_better_than_untrained(evaluations):
    t, u = evaluations["trained"], evaluations["untrained"]
    assert t.key["tracking_error"] < u.key["tracking_error"] - 0.15, (t.key, u.key)
    tt = t.tables["tracking"].set_index(["robot", "segment"])
    tu = u.tables["tracking"].set_index(["robot", "segment"])
    # the trained policy goes the commanded way in every moving segment, the untrained one much less
    for seg in ("forward", "backward", "turn"):
        assert tt.loc[("tiangou", seg), "relative_error"] < tu.loc[("tiangou", seg), "relative_error"], seg
    from tiangou.evaluate.metrics import better

    won, reason = better(t.key, u.key)
    assert won and "tracking error" in reason


def test_sequence_traces_and_go1_beside_tiangou(evaluations, tiny_cfg):
    ev = evaluations["trained"]
    seq, go1 = ev.traces["sequence"], ev.traces["go1_sequence"]
    total = tiny_cfg.evaluate.sequence_seconds
    assert seq[seq["t"] >= 0]["t"].max() == pytest.approx(total, abs=0.05)
    assert total <= go1["t"].max() <= total + 4 * 0.5  # whole gait cycles: at most one more cycle per segment
    for tr in (seq, go1):
        assert set(tr[tr["t"] >= 0]["segment"]) == {"forward", "backward", "turn", "stand"}
    # the commands in the trace are the sequence's, for both robots
    assert seq.loc[seq["segment"] == "backward", "cmd_vx"].eq(-0.8).all()
    assert go1.loc[go1["segment"] == "turn", "cmd_yaw_rate"].eq(1.0).all()
    g = ev.tables["tracking"].set_index(["robot", "segment"])
    assert g.loc[("go1", "forward"), "achieved"] > 0.5  # the MPC walks the Go1 forward
    assert g.loc[("go1", "turn"), "achieved"] > 0.5
    # FR-hip torque and body orientation are recorded for both robots (Figs. 14-15)
    joint = ev.tables["joint"].set_index("robot")
    assert joint.loc["tiangou", "joint"] == "FR_extension_joint" and joint.loc["go1", "joint"] == "FR_hip_joint"
    assert (joint["peak_abs_torque_nm"] > 0).all() and (joint["angle_range_rad"] > 0).all()
    assert seq["yaw"].iloc[-1] - seq[seq["t"] >= 0]["yaw"].iloc[0] > 0.1  # it turned left


def test_load_mid_walk_and_mobility(evaluations, tiny_cfg):
    ev = evaluations["trained"]
    mob = ev.tables["mobility"].set_index("walk")
    assert set(mob.index) == {"no_load", "load", "load_mid_walk", "turn"}
    mid = ev.traces["load_mid_walk"]
    at = tiny_cfg.evaluate.mobility.load_at_s
    assert mid.loc[mid["t"] < at - 0.05, "payload_kg"].eq(0).all() and mid.loc[mid["t"] >= at + 0.05, "payload_kg"].eq(40).all()
    r = mob.loc["load_mid_walk"]
    assert r["height_dip_m"] < r["height_before_m"]  # 40 kg pushes the body down
    assert ev.traces["mobility_load"]["payload_kg"].eq(40).all()
    assert np.isfinite(mob.loc["no_load", "peak_mps"])
    # the peak is read after the settle time: a policy that falls under 40 kg before then has none
    assert np.isfinite(mob.loc["load", "peak_mps"]) or ev.traces["mobility_load"]["fallen"].astype(bool).any()


def test_a_hard_push_ends_the_walk_with_a_fall(trained_bundle):
    from tiangou.evaluate.metrics import survival
    from tiangou.evaluate.simulate import Conditions, run_tiangou

    cfg = load_config()
    seg = [CommandSegment(name="forward", seconds=2.0, vx=0.9)]
    tr = run_tiangou(trained_bundle, cfg.deploy, seg, Conditions(push_newtons=3000, push_at_s=0.2, push_duration_s=0.3),
                     start_s=2.5)
    assert tr.attrs["fell_at"] is not None and tr["fallen"].iloc[-1]
    assert 0 < survival(tr, 2.0) < 1
    assert tr["t"].iloc[-1] < 2.0  # the trace ends at the fall


def test_summary_sets_each_figure_beside_the_paper(evaluations):
    s = evaluations["trained"].tables["summary"]
    assert {"measure", "unit", "measured", "paper", "goal", "verdict"} <= set(s.columns)
    assert set(s["verdict"]) <= {"pass", "fail", "n/a"}
    text = " ".join(s["paper"].astype(str))
    for paper in ("1.233", "0.719", "0.5", "0.39", "0.42", "1.1", "-0.8"):
        assert paper in text
    fwd = s[s["measure"].str.startswith("forward: vx") & s["measure"].str.contains("Tiangou")].iloc[0]
    assert fwd["verdict"] == ("pass" if abs(fwd["measured"] - 0.9) <= 0.25 * 0.9 else "fail")


def test_outputs_tables_figures_and_report(evaluations, tiny_cfg, tmp_path):
    from tiangou.evaluate.suite import write_outputs

    files = write_outputs(evaluations["trained"], tiny_cfg.evaluate, tmp_path, comparison={"decision": "promoted"})
    for name in ("tracking", "joint", "mobility", "robustness", "summary", "traces", "sim_to_sim"):
        assert not pd.read_parquet(files[name]).empty
    pngs = [p for p in files.values() if p.suffix == ".png"]
    assert {p.stem for p in pngs} >= {"fig12_forward_tracking", "fig13_turn_tracking", "fig14_fr_hip", "fig15_body",
                                      "fig16_mobility", "fig17_load_and_turn", "fig_robustness"}
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)
    html = files["report"].read_text()
    assert html.count("data:image/png;base64,") == len(pngs)
    assert "1.233" in html and "promoted" in html
    assert "Sim-to-sim" in html and "cross-check" in html
    assert not list(tmp_path.glob("*.tmp*"))  # nothing half-written left behind
    # the default videos: the sequence (Tiangou beside Go1), the load put on, the push, the cross-check
    from tiangou.render.video import probe_video

    e, v = tiny_cfg.evaluate, tiny_cfg.evaluate.video
    walk_s = {"sequence": e.start_s + e.sequence_seconds, "load_mid_walk": e.start_s + e.mobility.seconds,
              "push": e.start_s + e.robustness.seconds, "sequence_mujoco": e.start_s + e.sequence_seconds}
    for name, seconds in walk_s.items():
        got = probe_video(files[f"video:{name}"])
        panels = 2 if name == "sequence" else 1
        assert (got.frames, got.width, got.height) == (round(seconds * v.fps), panels * v.width, v.height), name
        assert abs(got.duration_s - seconds) <= 0.5 / v.fps + 1e-6, (name, got.duration_s)  # whole frames
        assert files[f"video:{name}:poster"].read_bytes()[:4] == b"\x89PNG"
    assert html.count("<video ") == 4 and html.count("data:video/webm;base64,") == 4
    assert f'data-seconds="{probe_video(files["video:sequence"]).duration_s:.3f}"' in html


def test_bad_settings_are_clear_errors(trained_bundle):
    from tiangou.evaluate.simulate import joystick_segments, run_tiangou

    cfg = load_config()
    with pytest.raises(ConfigError, match="segment 'sprint'.*exceeds the full-stick forward command 0.9"):
        joystick_segments([CommandSegment(name="sprint", seconds=1, vx=2.0)], cfg.deploy.agent.joystick)
    with pytest.raises(ConfigError, match="evaluate.joints: robot 'tiangou' has no joint 'FR_hip_joint'"):
        run_tiangou(trained_bundle, cfg.deploy, [CommandSegment(name="f", seconds=0.1, vx=0.5)], joint="FR_hip_joint")
    with pytest.raises(ConfigError, match="forward/backward or a turn, not both"):
        load_config(overrides=["evaluate.sequence=[{name: x, seconds: 1, vx: 0.5, yaw_rate: 0.5}]"])
    with pytest.raises(ConfigError, match="segment names must be unique"):
        load_config(overrides=["evaluate.sequence=[{name: a, seconds: 1}, {name: a, seconds: 1}]"])
    with pytest.raises(ConfigError, match="evaluate.cross_check"):
        load_config(overrides=["evaluate.cross_check=[gazebo]"])


def test_tracking_table_counts_unreached_segments_as_full_error():
    from tiangou.evaluate.metrics import tracking_error, tracking_table

    segs = [CommandSegment(name="f", seconds=1.0, vx=1.0), CommandSegment(name="b", seconds=1.0, vx=-1.0)]
    t = np.arange(0, 0.8, 0.02)  # fell at 0.8 s, inside the first segment
    tr = pd.DataFrame({"t": t, "vx": 0.9, "vy": 0.0, "yaw_rate": 0.0, "height": 0.5, "fallen": False})
    tr.loc[tr.index[-1], "fallen"] = True
    tab = tracking_table(tr, segs, settle_s=0.2, tolerance=0.25, stand_tolerance=0.15)
    assert tab["reached"].tolist() == [True, False] and tab["tracked"].tolist() == [True, False]
    assert tracking_error(tab) == pytest.approx((0.1 + 1.0) / 2)


def test_sim_to_sim_walks_the_sequence_in_the_other_simulator(evaluations, trained_bundle, tiny_cfg):
    """The cross-check walks the same sequence in MuJoCo and sets it beside PyBullet's, in the table, the
    summary and the report; the trained policy stays up and goes forward in both, and tracks better than the untrained one."""
    ev, un = evaluations["trained"], evaluations["untrained"]
    assert ev.traces["sequence"].attrs["backend"] == "pybullet"
    assert ev.traces["sequence [mujoco]"].attrs["backend"] == "mujoco"
    s2s = ev.tables["sim_to_sim"].set_index("simulator")
    assert list(s2s.index) == ["pybullet", "mujoco"] and list(s2s["role"]) == ["evaluation", "cross-check"]
    assert s2s.loc["pybullet", "tracking_error"] == pytest.approx(ev.key["tracking_error"])
    assert (s2s["survival"] == 1.0).all() and (s2s["forward: vx [m/s]"] > 0).all()
    u2s = un.tables["sim_to_sim"].set_index("simulator")
    assert u2s.loc["mujoco", "tracking_error"] > s2s.loc["mujoco", "tracking_error"]
    measures = set(ev.tables["summary"]["measure"])
    assert "sim-to-sim: sequence survival in mujoco" in measures
    assert ev.key["sim_to_sim_survival"] == 1.0
    # the other way round: walks in MuJoCo, cross-checked in PyBullet; and no cross-check at all
    from tiangou.evaluate.suite import sim_to_sim_table

    flipped = sim_to_sim_table({"mujoco": ev.traces["sequence [mujoco]"], "pybullet": ev.traces["sequence"]}, tiny_cfg.evaluate)
    assert list(flipped["simulator"]) == ["mujoco", "pybullet"]
    assert flipped["survival"].tolist() == s2s["survival"].iloc[::-1].tolist()
