"""Command switches of a policy through the robot agent, at switch times spread over a gait cycle (prints figures).

The evaluation's switch walk (``evaluate.switches`` walks the same at its own settings): the robot agent drives the
simulated Tiangou in lockstep (PyBullet, the safety layer on), a 2.5 s start-up, the first command for T s, then the
second for ``--after`` s. T runs over ``--phases`` values ``--step`` apart from ``--first``, so the switch lands at
different points of the gait cycle (the evaluation's sequence switches at one point only); the second command's
first joystick message is sent at the switch, so the agent switches at its next control tick (0.02 s). A switch
**holds** when the robot did not fall, its base never sinks below ``--min-height`` after the switch and, after the
second command's first 2 s, it moves in the commanded direction at half the commanded speed or more (forward speed
for forward/backward, yaw rate for a turn): :func:`tiangou.evaluate.metrics.switch_figures`.

``--compare`` runs every switch twice: with ``deploy.agent.reverse_via_stand_s`` as configured and at 0 (every
switch direct).

    .venv/bin/python bench/bench_switches.py                    # 4 pairs x 6 switch times, ~2 min
    .venv/bin/python bench/bench_switches.py --compare --phases 12 --step 0.04
    .venv/bin/python bench/bench_switches.py --pairs forward:backward --bundle other.zip
"""

from __future__ import annotations

import argparse

import numpy as np

from tiangou.config import load_config
from tiangou.errors import ConfigError
from tiangou.evaluate.metrics import switch_figures
from tiangou.evaluate.simulate import joystick_command, run_tiangou
from tiangou.paths import data_dir


def switch(cfg, data: bytes, first: str, second: str, t_switch: float) -> dict:
    """One run through the evaluation's walk (:func:`tiangou.evaluate.simulate.run_tiangou`, a 2.5 s start):
    ``first`` for ``t_switch`` s, then ``second`` for ``evaluate.switches.after_s``; the evaluation's switch
    figures (:func:`tiangou.evaluate.metrics.switch_figures`) under ``evaluate.switches``."""
    sc, joystick = cfg.evaluate.switches, cfg.deploy.agent.joystick
    s1, s2 = joystick_command(first, t_switch, joystick), joystick_command(second, sc.after_s, joystick)
    trace = run_tiangou(data, cfg.deploy, [s1, s2], start_s=2.5)
    return {"t": t_switch, **switch_figures(trace, s1, s2, sc.settle_s, sc.min_height_m, sc.min_fraction)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bundle", default=str(data_dir() / "policies" / "command" / "deploy_bundle.zip"))
    ap.add_argument("--pairs", default="forward:backward,backward:forward,forward:left,left:right",
                    help="FIRST:SECOND joystick actions, comma-separated")
    ap.add_argument("--phases", type=int, default=6, help="switch times per pair")
    ap.add_argument("--first", type=float, default=2.0, help="the earliest switch [s after the first command]")
    ap.add_argument("--step", type=float, default=0.08, help="between switch times [s]")
    ap.add_argument("--after", type=float, default=5.0, help="how long the second command plays [s]")
    ap.add_argument("--min-height", type=float, default=0.35, help="base height a held switch stays above [m]")
    ap.add_argument("--compare", action="store_true", help="also every switch direct (reverse_via_stand_s 0)")
    ap.add_argument("--set", action="append", default=[], dest="overrides")
    args = ap.parse_args()
    pairs = [p.split(":") for p in args.pairs.split(",") if p]
    if any(len(p) != 2 for p in pairs):
        ap.error(f"--pairs: expected FIRST:SECOND, comma-separated, got {args.pairs!r}")
    # the flags are evaluate.switches' settings, so the switch times and what held are the evaluation's
    switches = [f"evaluate.switches.pairs=[{', '.join(f'[{a}, {b}]' for a, b in pairs)}]",
                f"evaluate.switches.count={args.phases}", f"evaluate.switches.first_s={args.first}",
                f"evaluate.switches.step_s={args.step}", f"evaluate.switches.after_s={args.after}",
                f"evaluate.switches.min_height_m={args.min_height}"]
    settings = [[*switches, *args.overrides]]
    if args.compare:
        settings.append([*settings[0], "deploy.agent.reverse_via_stand_s=0"])
    try:
        cfgs = [load_config(overrides=o) for o in settings]
    except ConfigError as exc:
        ap.error(str(exc))
    data = open(args.bundle, "rb").read()
    sc = cfgs[0].evaluate.switches
    times = sc.times()
    print(f"{args.bundle}: switch times {times} s; held = no fall, no sink below {sc.min_height_m} m and "
          f"{sc.min_fraction:g} of the commanded speed or more after the second command's first {sc.settle_s:g} s")
    print(f"{'switch':<20} {'via stand [s]':>13} {'held':>6}  {'lowest base [m]':>15}  {'achieved / commanded':>20}")
    for first, second in sc.pairs:
        for cfg in cfgs:
            runs = [switch(cfg, data, first, second, t) for t in times]
            held = sum(r["held"] for r in runs)
            low = min(r["lowest_height_m"] for r in runs)
            got = np.median([r["achieved"] for r in runs])
            print(f"{first + ' -> ' + second:<20} {cfg.deploy.agent.reverse_via_stand_s:>13g} {held:>3}/{len(runs):<2}"
                  f"  {low:>15.2f}  {got:>+9.2f} / {runs[0]['commanded']:+.2f} (median)", flush=True)
            print("    per switch time: " + " ".join(f"{r['t']:g}:{'ok' if r['held'] else 'NO'}" for r in runs), flush=True)


if __name__ == "__main__":
    main()
