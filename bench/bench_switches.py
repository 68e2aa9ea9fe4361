"""Command switches of a policy through the robot agent, at switch times spread over a gait cycle (prints figures).

The robot agent drives the simulated Tiangou in lockstep (:class:`tiangou.deploy.lockstep.Lockstep`, PyBullet, the
safety layer on): a 2.5 s start-up, the first command for T s, then the second for ``--after`` s. T runs over
``--phases`` values ``--step`` apart from ``--first``, so the switch lands at different points of the gait cycle
(the evaluation's sequence switches at one point only); the second command's first joystick message is sent at
the switch, so the agent switches at its next control tick (0.02 s). A switch **holds** when the base never sinks below
``--min-height`` after it and, over the second command's last ``--after`` − 2 s, the robot moves in the commanded
direction at half the commanded speed or more (forward speed for forward/backward, yaw rate for a turn).

``--compare`` runs every switch twice: with ``deploy.agent.reverse_via_stand_s`` as configured and at 0 (every
switch direct, as the paper's agent).

    .venv/bin/python bench/bench_switches.py                    # 4 pairs x 6 switch times, ~5 min
    .venv/bin/python bench/bench_switches.py --compare --phases 12 --step 0.04
    .venv/bin/python bench/bench_switches.py --pairs forward:backward --bundle other.zip
"""

from __future__ import annotations

import argparse

import numpy as np

from tiangou.config import load_config
from tiangou.deploy.joystick import parse_script
from tiangou.deploy.lockstep import Lockstep
from tiangou.paths import data_dir


def _commanded(action: str, joystick) -> tuple[int, float]:
    """(0: forward speed, 1: yaw rate; the commanded value) of a joystick action at full stick."""
    return {"forward": (0, joystick.max_forward), "backward": (0, -joystick.max_backward),
            "left": (1, joystick.max_yaw_rate), "right": (1, -joystick.max_yaw_rate)}[action]


def switch(cfg, data: bytes, first: str, second: str, t_switch: float, after: float, min_height: float) -> dict:
    """One run: ``first`` for ``t_switch`` s, then ``second`` for ``after`` s; what happened after the switch."""
    ls = Lockstep(cfg.deploy, bytes(32))
    try:
        assert ls.push(data).accepted
        ls.run(2.5)
        n0 = len(ls.sim.samples)
        for seg in parse_script(f"{t_switch}:{first},{after}:{second}"):  # a joystick message at the switch itself
            ls.run(seg.seconds, [seg])
        s = ls.sim.samples[n0:]
        t = np.array([x.t for x in s]) - s[0].t
        z = np.array([x.pos[2] for x in s])
        yaw = np.array([x.yaw for x in s])
        v_body = np.array([np.cos(y) * x.lin_vel[0] + np.sin(y) * x.lin_vel[1] for x, y in zip(s, yaw, strict=True)])
        wz = np.array([x.yaw_rate for x in s])
        late = t >= t_switch + 2.0
        axis, want = _commanded(second, cfg.deploy.agent.joystick)
        got = float((v_body if axis == 0 else wz)[late].mean())
        low = float(z[t >= t_switch].min())
        fallen = ls.sim.fallen()
        held = not fallen and low >= min_height and got * np.sign(want) >= 0.5 * abs(want)
        return {"t": t_switch, "min_height": low, "achieved": got, "commanded": want, "fallen": fallen, "held": held}
    finally:
        ls.close()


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
    pairs = [tuple(p.split(":")) for p in args.pairs.split(",") if p]
    for p in pairs:
        if len(p) != 2:
            ap.error(f"--pairs: expected FIRST:SECOND, got {':'.join(p)!r}")
        for a in p:
            if a not in ("forward", "backward", "left", "right"):
                ap.error(f"--pairs: {a!r} is not one of forward, backward, left, right")
    data = open(args.bundle, "rb").read()
    settings = [args.overrides]
    if args.compare:
        settings.append([*args.overrides, "deploy.agent.reverse_via_stand_s=0"])
    times = [round(args.first + k * args.step, 4) for k in range(args.phases)]
    print(f"{args.bundle}: switch times {times} s; held = no sink below {args.min_height} m and half the commanded "
          f"speed or more over the last {args.after - 2:g} s")
    print(f"{'switch':<20} {'via stand [s]':>13} {'held':>6}  {'lowest base [m]':>15}  {'achieved / commanded':>20}")
    for first, second in pairs:
        for overrides in settings:
            cfg = load_config(overrides=overrides)
            runs = [switch(cfg, data, first, second, t, args.after, args.min_height) for t in times]
            held = sum(r["held"] for r in runs)
            low = min(r["min_height"] for r in runs)
            got = np.median([r["achieved"] for r in runs])
            print(f"{first + ' -> ' + second:<20} {cfg.deploy.agent.reverse_via_stand_s:>13g} {held:>3}/{len(runs):<2}"
                  f"  {low:>15.2f}  {got:>+9.2f} / {runs[0]['commanded']:+.2f} (median)", flush=True)
            print("    per switch time: " + " ".join(f"{r['t']:g}:{'ok' if r['held'] else 'NO'}" for r in runs), flush=True)


if __name__ == "__main__":
    main()
