"""The whole evaluation of one policy bundle: every walk, the tidy tables, the summary beside the paper.

:func:`evaluate_bundle` runs (each optional part per the ``evaluate`` section):

========================  =====================================================================
``sequence``              the joystick sequence, Tiangou under the policy (and Go1 under the MPC)
``mobility_no_load``      full forward command, no load (Fig. 16)
``mobility_load``         the same carrying ``payload_kg`` from the start (Fig. 16)
``load_mid_walk``         the load put on ``load_at_s`` into the walk (Fig. 17, height)
``turn``                  full left-turn command for ``turn_seconds`` (Fig. 17, yaw)
``robustness``            a forward walk per push, friction and mass condition
``switch: A -> B at T s``  ``switches``: command A for T s, then B, for each pair and each of the switch
                          times spread over the gait cycle (the ``switches`` and ``switch_walks``
                          tables; the key's ``switches_held``)
``sequence [<backend>]``  sim-to-sim: the joystick sequence again in each ``cross_check``
                          simulator other than ``backend`` (the ``sim_to_sim`` table)
========================  =====================================================================

:class:`Evaluation` holds the traces, the tables (``tracking``, ``mobility``, ``robustness``,
``switches``, ``summary``) and the key figures (``survival``, ``tracking_error``: what the champion comparison
ranks by). :func:`write_outputs` writes each table as parquet, the figures as PNG and the
self-contained HTML report.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from tiangou.evaluate import metrics as M
from tiangou.evaluate.config import CommandSegment, EvaluateConfig
from tiangou.evaluate.simulate import Conditions, joystick_command, run_go1, run_tiangou

if TYPE_CHECKING:
    from tiangou.config import Config
    from tiangou.deploy.config import DeployConfig
    from tiangou.go1.config import GaitsConfig
    from tiangou.render.film import Shot
    from tiangou.render.track import Track

Progress = Callable[[str], None]


@dataclass(frozen=True)
class EvaluationSections:
    """The sections an evaluation reads, without the rest of a configuration (what a task rebuilds from
    plain data); a :class:`tiangou.config.Config` has the same attributes."""

    evaluate: EvaluateConfig
    deploy: DeployConfig
    gaits: GaitsConfig


@dataclass
class Evaluation:
    traces: dict[str, pd.DataFrame]
    tables: dict[str, pd.DataFrame]
    key: dict[str, float]
    learning: dict[str, pd.DataFrame] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    shots: list[Shot] = field(default_factory=list)  #: what to film (evaluate.video)


def _verdict(ok: bool | None) -> str:
    return "n/a" if ok is None else ("pass" if ok else "fail")


def _summary(cfg: EvaluateConfig, ev: Evaluation) -> pd.DataFrame:
    """Rows: measure, unit, measured, paper, goal, verdict (a plain pass/fail against the goal)."""
    p, tol = cfg.paper, cfg.tolerance
    rows: list[dict[str, Any]] = []

    def add(measure: str, unit: str, measured: float | None, paper: str, goal: str, ok: bool | None) -> None:
        rows.append({"measure": measure, "unit": unit, "measured": measured, "paper": paper, "goal": goal,
                     "verdict": _verdict(ok)})

    seq = ev.tables["tracking"]
    tg = seq[seq["robot"] == "tiangou"]
    add("sequence survival (Tiangou)", "fraction", ev.key["survival"], "1 (no fall)", "1.0", ev.key["survival"] >= 1.0)
    for _, r in tg.iterrows():
        paper = {"forward": f"{p.forward_mps:g}", "backward": f"{p.backward_mps:g}",
                 "left": f"{p.turn_radps[0]:g}–{p.turn_radps[1]:g}", "right": f"-{p.turn_radps[1]:g}–-{p.turn_radps[0]:g}",
                 "stand": "0"}[r["kind"]]
        if r["kind"] == "stand":
            add(f"{r['segment']}: speed while standing (Tiangou)", "m/s", r["achieved"],
                paper, f"< {cfg.stand_tolerance:g}", bool(r["tracked"]))
            continue
        add(f"{r['segment']}: {r['quantity']} under {r['commanded']:g} {r['unit']} (Tiangou)", r["unit"],
            r["achieved"], paper, f"within {tol:.0%} of {r['commanded']:g}", bool(r["tracked"]))
    go = seq[seq["robot"] == "go1"]
    for _, r in go.iterrows():
        if r["kind"] == "stand":
            continue
        paper = {"forward": f"{p.go1_forward_mps:g}", "backward": f"-{p.go1_forward_mps:g}",
                 "left": f"{p.go1_turn_radps:g}", "right": f"-{p.go1_turn_radps:g}"}[r["kind"]]
        add(f"{r['segment']}: {r['quantity']} under {r['commanded']:g} {r['unit']} (Go1, MPC)", r["unit"],
            r["achieved"], paper, f"within {tol:.0%} of {r['commanded']:g}", bool(r["tracked"]))
    if "joint" in ev.tables:
        for _, r in ev.tables["joint"].iterrows():
            peak = p.fr_hip_peak_torque_nm[0 if r["robot"] == "tiangou" else 1]
            add(f"FR-hip peak |torque| ({r['robot']})", "N·m", r["peak_abs_torque_nm"], f"{peak:g}", "—", None)
    mob = ev.tables.get("mobility")
    if mob is not None and len(mob):
        m = mob.set_index("walk")
        if "no_load" in m.index:
            add("peak speed, no load", "m/s", m.loc["no_load", "peak_mps"], f"{p.no_load_peak_mps:g}",
                f"≥ {p.no_load_peak_mps * (1 - tol):.3g}", m.loc["no_load", "peak_mps"] >= p.no_load_peak_mps * (1 - tol))
            add("mean speed, no load", "m/s", m.loc["no_load", "mean_mps"], "0.6–0.8", "—", None)
        if "load" in m.index:
            add(f"peak speed, {cfg.mobility.payload_kg:g} kg", "m/s", m.loc["load", "peak_mps"], f"{p.load_peak_mps:g}",
                f"≥ {p.load_peak_mps * (1 - tol):.3g}", m.loc["load", "peak_mps"] >= p.load_peak_mps * (1 - tol))
            add(f"mean speed, {cfg.mobility.payload_kg:g} kg", "m/s", m.loc["load", "mean_mps"], "0.2–0.6", "—", None)
            add(f"survival, {cfg.mobility.payload_kg:g} kg walk", "fraction", m.loc["load", "survival"], "1", "1.0",
                m.loc["load", "survival"] >= 1.0)
        if "load_mid_walk" in m.index:
            r = m.loc["load_mid_walk"]
            add("height before the load", "m", r["height_before_m"], f"{p.height_m[0]:g}", "—", None)
            add("height dip under the load", "m", r["height_dip_m"], f"{p.height_m[1]:g}", "—", None)
            add("height recovered", "m", r["height_recovered_m"], f"{p.height_m[2]:g}",
                "recovers above the dip", bool(r["height_recovered_m"] > r["height_dip_m"]) if r["survival"] >= 1 else False)
        if "turn" in m.index:
            add("yaw turned in the long turn", "rad", m.loc["turn", "yaw_turned_rad"], "> 5", "—", None)
    rob = ev.tables.get("robustness")
    if rob is not None and len(rob):
        for _, r in rob.iterrows():
            add(f"survival: {r['condition']}", "fraction", r["survival"], "—", "1.0", r["survival"] >= 1.0)
    sw = ev.tables.get("switches")
    if sw is not None and len(sw):
        for _, r in sw.iterrows():
            add(f"switches held: {r['first']} → {r['second']} ({r['walks']} points of the gait cycle)", "fraction",
                r["held_fraction"], "—", "1.0", r["held_fraction"] >= 1.0)
    s2s = ev.tables.get("sim_to_sim")
    if s2s is not None and len(s2s) > 1:
        own = s2s.iloc[0]
        for _, r in s2s.iloc[1:].iterrows():
            add(f"sim-to-sim: sequence survival in {r['simulator']}", "fraction", r["survival"], "—", "1.0",
                r["survival"] >= 1.0)
            add(f"sim-to-sim: tracking error in {r['simulator']} − in {own['simulator']}", "fraction",
                r["tracking_error"] - own["tracking_error"], "—", "—", None)
    return pd.DataFrame(rows)


def sim_to_sim_table(walks: dict[str, pd.DataFrame], ecfg: EvaluateConfig) -> pd.DataFrame:
    """One row per simulator (the first the evaluation's own) of the joystick sequence: survival, when it
    fell, tracking error, segments tracked, and each segment's achieved command and mean height."""
    rows = []
    for i, (backend, tr) in enumerate(walks.items()):
        tab = M.tracking_table(tr, list(ecfg.sequence), ecfg.settle_s, ecfg.tolerance, ecfg.stand_tolerance)
        row: dict[str, Any] = {"simulator": backend, "role": "evaluation" if i == 0 else "cross-check",
                               "survival": M.survival(tr, ecfg.sequence_seconds),
                               "fell_at_s": tr.attrs.get("fell_at") if tr.attrs.get("fell_at") is not None else float("nan"),
                               "tracking_error": M.tracking_error(tab), "segments_tracked": float(tab["tracked"].mean())}
        for _, r in tab.iterrows():
            row[f"{r['segment']}: {r['quantity']} [{r['unit']}]"] = r["achieved"]
        row["mean_height_m"] = float(tab["mean_height_m"].mean())
        rows.append(row)
    return pd.DataFrame(rows)


def _shots(ecfg: EvaluateConfig, tracks: dict[str, Track], traces: dict[str, pd.DataFrame],
           others: Sequence[str]) -> list[Shot]:
    """The videos of the filmed walks (``evaluate.video``): each spans its walk's planned length, from the
    standing start; after a fall the robot lies where it fell (the title says when)."""
    from tiangou.render.film import Shot
    from tiangou.render.track import Panel

    vc, out = ecfg.video, []

    def span(name: str, seconds: float) -> float:
        return ecfg.start_s + seconds

    def fell(name: str) -> str:
        at = traces[name].attrs.get("fell_at")
        return "" if at is None else f" (fell at {at:.1f} s)"

    def sim(backend: str) -> str:
        return backend if vc.renderer == "auto" else vc.renderer

    if "sequence" in tracks:
        panels = [Panel([tracks["sequence"]], "Tiangou")]
        if "go1_sequence" in tracks:
            panels.append(Panel([tracks["go1_sequence"]], ""))
        out.append(Shot("sequence", f"The joystick sequence in {ecfg.backend}: Tiangou under the policy"
                        + (", Go1 under the MPC" if len(panels) > 1 else "") + fell("sequence"), panels, sim(ecfg.backend),
                        -ecfg.start_s, span("sequence", ecfg.sequence_seconds)))
    for name in [n for n in tracks if n.startswith("robustness: push") or n == "load_mid_walk"]:
        seconds = ecfg.mobility.seconds if name == "load_mid_walk" else ecfg.robustness.seconds
        title = (f"{ecfg.mobility.payload_kg:g} kg put on {ecfg.mobility.load_at_s:g} s into a forward walk"
                 if name == "load_mid_walk" else f"Forward walk, {name.removeprefix('robustness: ')} sideways")
        stem = "load_mid_walk" if name == "load_mid_walk" else "push"
        out.append(Shot(stem, title + fell(name), [Panel([tracks[name]], "Tiangou")], sim(ecfg.backend), -ecfg.start_s,
                        span(name, seconds)))
    for b in others:
        name = f"sequence [{b}]"
        if name in tracks:
            out.append(Shot(f"sequence_{b}", f"Sim-to-sim: the joystick sequence in {b}" + fell(name),
                            [Panel([tracks[name]], f"Tiangou in {b}")], sim(b), -ecfg.start_s,
                            span(name, ecfg.sequence_seconds)))
    return out


def evaluate_bundle(bundle: bytes, cfg: Config | EvaluationSections, progress: Progress | None = None,
                    learning: dict[str, pd.DataFrame] | None = None) -> Evaluation:
    """Run the evaluation (module docstring) of ``bundle`` under the full config ``cfg`` (its
    ``evaluate``, ``deploy`` and ``gaits`` sections). ``learning``: optional training curves per
    configuration (``step``, ``metric``, ``value``), passed through to the report (Figs. 9–10)."""
    ecfg: EvaluateConfig = cfg.evaluate
    say = progress or (lambda _m: None)
    dep = cfg.deploy
    j_t = ecfg.joints.get("tiangou", "FR_extension_joint")
    seq = list(ecfg.sequence)
    traces: dict[str, pd.DataFrame] = {}
    vc = ecfg.video
    filmed = set(vc.walks) if vc.enabled else set()
    tracks: dict[str, Track] = {}

    def walk(name: str, segments: list[CommandSegment], cond: Conditions | None = None,
             backend: str | None = None, film: bool = False) -> pd.DataFrame:
        say(f"Tiangou: {name}")
        poses = None
        if film:
            from tiangou.render.track import PoseRecorder

            poses = PoseRecorder(vc.fps, dep.agent.robot)
        df = run_tiangou(bundle, dep, segments, cond, ecfg.start_s, j_t, ecfg.transport, backend=backend or ecfg.backend,
                         poses=poses)
        traces[name] = df
        if poses is not None:
            tracks[name] = poses.track()
        return df

    walk("sequence", seq, film="sequence" in filmed)
    others = [b for b in dict.fromkeys(ecfg.cross_check) if b != ecfg.backend]
    for b in others:
        walk(f"sequence [{b}]", seq, backend=b, film="cross_check" in filmed)
    if ecfg.go1:
        say("Go1 (MPC): sequence")
        go1_poses: list | None = [] if "sequence" in filmed else None
        traces["go1_sequence"] = run_go1(seq, cfg.gaits, ecfg.joints.get("go1", "FR_hip_joint"), poses=go1_poses)
        if go1_poses:
            tracks["go1_sequence"] = go1_poses[0]
    tracking = []
    for robot, name in (("tiangou", "sequence"), ("go1", "go1_sequence")):
        if name in traces:
            tab = M.tracking_table(traces[name], seq, ecfg.settle_s, ecfg.tolerance, ecfg.stand_tolerance)
            tab.insert(0, "robot", robot)
            tab["survival"] = M.survival(traces[name], ecfg.sequence_seconds)
            tracking.append(tab)
    tables: dict[str, pd.DataFrame] = {"tracking": pd.concat(tracking, ignore_index=True)}
    joint_rows = []
    for robot, name in (("tiangou", "sequence"), ("go1", "go1_sequence")):
        if name in traces:
            tr = traces[name]
            moving = tr[tr["t"] >= 0]
            joint_rows.append({"robot": robot, "joint": tr.attrs.get("joint"),
                               "peak_abs_torque_nm": float(moving["joint_tau"].abs().max()),
                               "rms_torque_nm": float((moving["joint_tau"] ** 2).mean() ** 0.5),
                               "angle_range_rad": float(moving["joint_q"].max() - moving["joint_q"].min()),
                               "peak_abs_velocity_radps": float(moving["joint_dq"].abs().max()),
                               "roll_std_rad": float(moving["roll"].std()), "pitch_std_rad": float(moving["pitch"].std())})
    tables["joint"] = pd.DataFrame(joint_rows)

    mc = ecfg.mobility
    if mc.enabled:
        fwd = [CommandSegment(name="forward", seconds=mc.seconds, vx=dep.agent.joystick.max_forward)]
        mob = []
        for walk_name, cond in (("no_load", Conditions()),
                                ("load", Conditions(payload_kg=mc.payload_kg, tell_agent_payload=True))):
            tr = walk(f"mobility_{walk_name}", fwd, cond)
            mob.append({"walk": walk_name, "payload_kg": cond.payload_kg, "survival": M.survival(tr, mc.seconds),
                        **M.speed_figures(tr, ecfg.settle_s, mc.speed_window_s)})
        tr = walk("load_mid_walk", fwd, Conditions(payload_kg=mc.payload_kg, payload_at_s=mc.load_at_s),
                  film="load_mid_walk" in filmed)
        mob.append({"walk": "load_mid_walk", "payload_kg": mc.payload_kg, "survival": M.survival(tr, mc.seconds),
                    **M.speed_figures(tr, ecfg.settle_s, mc.speed_window_s), **M.load_figures(tr, mc.load_at_s)})
        turn = [CommandSegment(name="turn", seconds=mc.turn_seconds, yaw_rate=dep.agent.joystick.max_yaw_rate)]
        tr = walk("turn", turn)
        mob.append({"walk": "turn", "payload_kg": 0.0, "survival": M.survival(tr, mc.turn_seconds),
                    **M.turn_figures(tr, ecfg.settle_s)})
        tables["mobility"] = pd.DataFrame(mob)

    rc = ecfg.robustness
    if rc.enabled:
        fwd = [CommandSegment(name="forward", seconds=rc.seconds, vx=dep.agent.joystick.max_forward)]
        conds: list[tuple[str, str, float, Conditions]] = []
        conds += [(f"push {f:g} N", "push_newtons", f, Conditions(push_newtons=f, push_at_s=rc.push_at_s,
                                                                  push_duration_s=rc.push_duration_s))
                  for f in rc.push_newtons]
        conds += [(f"friction {mu:g}", "friction", mu, Conditions(friction=mu)) for mu in rc.friction]
        conds += [(f"trunk mass x{s:g}", "mass_scale", s, Conditions(mass_scale=s)) for s in rc.mass_scale]
        rows = []
        strongest = f"push {max(rc.push_newtons):g} N" if rc.push_newtons else None
        for label, factor, value, cond in conds:
            tr = walk(f"robustness: {label}", fwd, cond, film="push" in filmed and label == strongest)
            moved = tr[tr["t"] >= 0]
            rows.append({"condition": label, "factor": factor, "value": value, "survival": M.survival(tr, rc.seconds),
                         "distance_m": float(moved["x"].iloc[-1] - moved["x"].iloc[0]) if len(moved) > 1 else 0.0})
        tables["robustness"] = pd.DataFrame(rows)

    sc = ecfg.switches
    if sc.enabled and sc.pairs:
        rows = []
        for first, second in sc.pairs:
            s2 = joystick_command(second, sc.after_s, dep.agent.joystick)
            for t_switch in sc.times():
                s1 = joystick_command(first, t_switch, dep.agent.joystick)
                tr = walk(f"switch: {first} -> {second} at {t_switch:g} s", [s1, s2])
                rows.append({"first": first, "second": second,
                             **M.switch_figures(tr, s1, s2, sc.settle_s, sc.min_height_m, sc.min_fraction)})
        tables["switch_walks"] = pd.DataFrame(rows)
        tables["switches"] = M.switch_table(tables["switch_walks"])

    if others:
        tables["sim_to_sim"] = sim_to_sim_table(
            {b: traces["sequence" if b == ecfg.backend else f"sequence [{b}]"] for b in [ecfg.backend, *others]}, ecfg)
    tg = tables["tracking"][tables["tracking"]["robot"] == "tiangou"]
    key = {"survival": float(tg["survival"].iloc[0]), "tracking_error": M.tracking_error(tg),
           "segments_tracked": float(tg["tracked"].mean())}
    if "robustness" in tables:
        key["robustness_survival"] = float(tables["robustness"]["survival"].mean())
    if "switch_walks" in tables:
        key["switches_held"] = float(tables["switch_walks"]["held"].mean())
    if "sim_to_sim" in tables:
        key["sim_to_sim_survival"] = float(tables["sim_to_sim"]["survival"].iloc[1:].min())
    ev = Evaluation(traces, tables, key, learning or {}, {"sequence_seconds": ecfg.sequence_seconds,
                                                          "simulator": ecfg.backend})
    ev.shots = _shots(ecfg, tracks, traces, others)
    tables["summary"] = _summary(ecfg, ev)
    return ev


def write_outputs(ev: Evaluation, cfg: EvaluateConfig, out_dir: str | Path, title: str = "Tiangou policy evaluation",
                  comparison: dict[str, Any] | None = None) -> dict[str, Path]:
    """Write ``<table>.parquet`` for every table and trace, the figures (PNG), the videos of ``ev.shots``
    (``videos/<name>.webm`` and a ``.png`` poster; keys ``video:<name>``, ``video:<name>:poster``) and
    ``report.html`` into ``out_dir``; returns name → path. Each file is written whole or not at all."""
    from tiangou.evaluate.figures import write_figures
    from tiangou.evaluate.report import write_report
    from tiangou.paths import atomic_write

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    for name, df in ev.tables.items():
        p = out / f"{name}.parquet"
        with atomic_write(p) as tmp:
            df.to_parquet(tmp, index=False)
        files[name] = p
    traces = pd.concat([df.assign(walk=name) for name, df in ev.traces.items()], ignore_index=True)
    p = out / "traces.parquet"
    with atomic_write(p) as tmp:
        traces.to_parquet(tmp, index=False)
    files["traces"] = p
    figures = write_figures(ev, cfg, out)
    files.update(figures)
    videos: dict[str, Any] = {}
    if ev.shots:
        import time

        from tiangou.render.film import render_shots

        wall0 = time.perf_counter()
        videos = render_shots(ev.shots, cfg.video, out / "videos")
        ev.meta["video_wall_s"] = round(time.perf_counter() - wall0, 2)
        for name, film in videos.items():
            files[f"video:{name}"] = film.video.path
            if film.poster is not None:  # none only for a film without frames
                files[f"video:{name}:poster"] = film.poster
            if film.gif is not None:
                files[f"video:{name}:gif"] = film.gif
    files["report"] = write_report(ev, cfg, figures, out / "report.html", title, comparison,
                                   videos={s.name: (s.title, videos[s.name]) for s in ev.shots})
    return files
