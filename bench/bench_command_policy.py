"""The committed command-following policy through the robot agent and the simulated Tiangou (prints figures).

Lockstep over ``memq://`` (:class:`tiangou.deploy.lockstep.Lockstep`), the agent's safety layer on: a
2.5 s start-up, then a joystick script; per segment the base displacement [m] and heading change [rad].

    .venv/bin/python bench/bench_command_policy.py          # ~5 s
    .venv/bin/python bench/bench_command_policy.py --script "8:forward,8:backward" --bundle other.zip
"""

from __future__ import annotations

import argparse

import numpy as np

from tiangou.config import load_config
from tiangou.deploy.joystick import parse_script
from tiangou.deploy.lockstep import Lockstep
from tiangou.paths import data_dir


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bundle", default=str(data_dir() / "policies" / "command" / "deploy_bundle.zip"))
    ap.add_argument("--script", default="6:forward,4:backward,4:left,4:right,3:stand")
    ap.add_argument("--set", action="append", default=[], dest="overrides")
    args = ap.parse_args()
    key = bytes(32)
    ls = Lockstep(load_config(overrides=args.overrides).deploy, key)
    assert ls.push(open(args.bundle, "rb").read()).accepted
    ls.run(2.5)
    print(f"{'segment':<14} {'clip':<14} {'dx [m]':>7} {'dy [m]':>7} {'dyaw [rad]':>10}  fallen   "
          f"(dx, dy: in the heading at the segment's start; dyaw unwrapped)")
    for seg in parse_script(args.script):
        d, y0, dyaw = ls.walk(seg)
        c, s_ = np.cos(y0), np.sin(y0)
        dx, dy = c * d[0] + s_ * d[1], -s_ * d[0] + c * d[1]
        print(f"{seg.seconds:g} s {seg.action:<9} {ls.agent.player.current.name:<14} {dx:7.3f} {dy:7.3f} "
              f"{dyaw:10.3f}  {ls.sim.fallen()}")
    ls.close()


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
