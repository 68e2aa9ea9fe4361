"""The evaluation library: walks through the robot agent, figures, the report; trained told from untrained."""

from __future__ import annotations

import itertools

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
    for name in ("tracking", "joint", "mobility", "robustness", "switches", "switch_walks", "summary", "traces",
                 "sim_to_sim"):
        assert not pd.read_parquet(files[name]).empty
    pngs = [p for p in files.values() if p.suffix == ".png"]
    assert {p.stem for p in pngs} >= {"fig12_forward_tracking", "fig13_turn_tracking", "fig14_fr_hip", "fig15_body",
                                      "fig16_mobility", "fig17_load_and_turn", "fig_robustness"}
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)
    html = files["report"].read_text()
    assert html.count("data:image/png;base64,") == len(pngs)
    assert "1.233" in html and "promoted" in html
    assert "Sim-to-sim" in html and "cross-check" in html
    assert "Command switches" in html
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


def test_a_switch_walk_plays_the_first_command_then_the_second(evaluations, tiny_cfg):
    """The tiny switch walk: forward for 2 s, then backward (the agent's pass through Stand between); the committed
    policy's switch holds, the untrained one's does not; the key and the summary carry it."""
    sc = tiny_cfg.evaluate.switches
    name = f"switch: forward -> backward at {sc.first_s:g} s"
    for label, held in (("trained", True), ("untrained", False)):
        ev = evaluations[label]
        tr = ev.traces[name]
        assert tr[tr["t"] >= 0]["t"].max() == pytest.approx(sc.first_s + sc.after_s, abs=0.05)
        assert tr.loc[(tr["t"] >= 0) & (tr["t"] < sc.first_s), "cmd_vx"].eq(0.9).all()
        assert tr.loc[tr["t"] >= sc.first_s + 0.01, "cmd_vx"].eq(-0.8).all()
        walks = ev.tables["switch_walks"]
        assert len(walks) == 1 and bool(walks["held"].iloc[0]) is held, (label, walks.to_dict("records"))
        row = ev.tables["switches"].iloc[0]
        assert (row["first"], row["second"], row["walks"], row["held"]) == ("forward", "backward", 1, int(held))
        assert ev.key["switches_held"] == float(held)
        from tiangou.evaluate.pick import row_of

        assert row_of(0, ev)["switches_held"] == float(held)  # what the pick's switches rule ranks by
        s = ev.tables["summary"].set_index("measure")
        assert s.loc["switches held: forward → backward (1 points of the gait cycle)", "verdict"] == (
            "pass" if held else "fail")
    trained = evaluations["trained"].tables["switch_walks"].iloc[0]
    assert trained["achieved"] < -0.4 and trained["lowest_height_m"] >= sc.min_height_m
    clips = evaluations["trained"].traces[name]["clip"]
    played = [c for c, _ in itertools.groupby(clips) if c]
    assert played == ["Stand", "Trot", "Stand", "Backward Trot"], played  # the start, forward, the pass, backward


def test_switch_figures_hold_only_upright_and_going_the_commanded_way():
    from tiangou.evaluate.metrics import switch_figures, switch_table

    first, second = CommandSegment(name="forward", seconds=1.0, vx=0.9), CommandSegment(name="left", seconds=2.0,
                                                                                         yaw_rate=1.0)
    t = np.arange(0, 3.0, 0.02)

    def walk(yaw_rate=0.8, height=0.5, low_at=None, fall=False):
        tr = pd.DataFrame({"t": t, "vx": 0.0, "vy": 0.0, "yaw_rate": yaw_rate, "height": height, "fallen": False})
        if low_at is not None:
            tr.loc[(tr["t"] - low_at).abs() < 0.011, "height"] = 0.3
        if fall:
            tr.loc[tr.index[-1], "fallen"] = True
        return switch_figures(tr, first, second, settle_s=1.0, min_height_m=0.35, min_fraction=0.5)

    ok = walk()
    assert ok["held"] and ok["quantity"] == "yaw_rate" and ok["commanded"] == 1.0 and ok["achieved"] == pytest.approx(0.8)
    assert not walk(yaw_rate=0.4)["held"]            # under half the command
    assert not walk(yaw_rate=-0.8)["held"]           # the wrong way
    assert not walk(low_at=1.5)["held"]              # sank below 0.35 m after the switch
    assert walk(low_at=0.5)["held"]                  # before the switch does not count
    assert not walk(fall=True)["held"]
    rows = pd.DataFrame([{"first": "forward", "second": "left", **walk()},
                         {"first": "forward", "second": "left", **walk(low_at=1.5), "switch_s": 1.08}])
    tab = switch_table(rows).iloc[0]
    assert (tab["walks"], tab["held"], tab["held_fraction"], tab["not_held_at_s"]) == (2, 1, 0.5, "1.08")
    assert tab["lowest_height_m"] == pytest.approx(0.3)


def test_switch_settings_are_checked():
    with pytest.raises(ConfigError, match="pairs.0.*two different commands"):
        load_config(overrides=["evaluate.switches.pairs=[[left, left]]"])
    with pytest.raises(ConfigError, match="evaluate.switches"):
        load_config(overrides=["evaluate.switches.pairs=[[forward, stand]]"])
    with pytest.raises(ConfigError, match="settle_s .* must be under after_s"):
        load_config(overrides=["evaluate.switches.settle_s=5.0"])
    assert load_config(overrides=["evaluate.switches.count=3", "evaluate.switches.step_s=0.04"]
                       ).evaluate.switches.times() == [2.0, 2.04, 2.08]
