"""Feasibility of the command preset's clips: CAR as printed against the preset `feasible`.

Simulates Go1 under MPC through the command preset's gaits (or reads --source), retargets each with CAR-JL
under both presets and prints, per clip: the quasi-static torque / limit p95 and max per joint kind, the share
of frames over the limit, the gear ratio per kind that puts the p95 at the limit, the same with 40 kg on board,
and the zero-action hold (achieved / reference forward speed or yaw rate, survival) in the env.

    python bench/bench_feasibility.py [--source go1_clip.parquet] [--seconds 5] [--presets command feasible]
        [--set retarget.feasibility.posture.raise_m=0.10 ...]

It also prints the stance feet's mean sliding speed (``stance_slip_speed_mps``): a body raised past the knees'
reach drags the stance feet, which lowers the torque figures without being a gait the robot can walk.
"""

from __future__ import annotations

import argparse
import time

from tiangou.config import load_config
from tiangou.retarget import retarget
from tiangou.retarget.checks import failed_checks
from tiangou.retarget.dynamics import closed_loop_check, torque_check
from tiangou.retarget.sources import load_source
from tiangou.robots import load_robot

GAITS = ["Stand", "Trot", "Backward Trot", "Turn Left", "Turn Right"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--source", help="a Go1 clip with the five gaits (default: simulate them under MPC)")
    ap.add_argument("--seconds", type=float, default=5.0, help="seconds per gait when simulating")
    ap.add_argument("--payload", type=float, default=40.0, help="payload for the loaded figures [kg]")
    ap.add_argument("--presets", nargs="+", default=["command", "feasible"], help="presets to compare (a+b merges)")
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    help="an override applied under every preset, section.key=value (repeatable)")
    args = ap.parse_args()
    base = load_config("command")
    go1 = load_robot("go1")
    if args.source:
        clip = load_source(args.source, go1)
    else:
        from tiangou.go1 import simulate_go1
        from tiangou.motion import log_to_clip

        clip = log_to_clip(simulate_go1(GAITS, args.seconds, base.section("gaits")))
    print("| preset | clip | p95 abd/thigh/calf | max abd/thigh/calf | frames over | stance slip [m/s] | gear ratio for p95 | "
          f"p95 calf, {args.payload:g} kg | command (vx, vy, yaw) | zero-action ratio | survival [s] | checks failed |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for preset in args.presets:
        cfg = load_config(preset, args.overrides)
        rc, tar = cfg.retarget, load_robot(cfg.retarget.target)
        for gait in GAITS:
            t0 = time.perf_counter()
            res = retarget(clip.select_gait(gait), go1, tar, rc, "car-jl")
            c = res.checks
            c.update(closed_loop_check(res.clip, cfg.env, rc.dynamics))
            loaded = torque_check(tar, res.clip, rc.dynamics, payload_kg=args.payload)
            kinds = ("abduction", "thigh", "calf")
            ratio = c["zero_action_speed_ratio"] if c["zero_action_speed_ratio"] == c["zero_action_speed_ratio"] \
                else c["zero_action_yaw_ratio"]
            failed = failed_checks(c)
            fe = res.feasibility
            print(f"| {preset} | {gait} | " + "/".join(f"{c[f'torque_ratio_p95_{k}']:.2f}" for k in kinds)
                  + " | " + "/".join(f"{c[f'torque_ratio_max_{k}']:.2f}" for k in kinds)
                  + f" | {100 * c['frames_over_limit']:.0f} % | {c['stance_slip_speed_mps']:.3f} | "
                  + "/".join(f"{c[f'transmission_needed_{k}']:.2f}" for k in kinds)
                  + f" | {loaded['torque_ratio_p95_calf']:.2f} | ({c['zero_action_reference_vx']:+.3f}, "
                  f"{_vy(res.clip):+.3f}, {c['zero_action_reference_yaw_rate']:+.3f}) | "
                  + ("—" if ratio != ratio else f"{ratio:.2f}")
                  + (f" (drift {c['zero_action_drift_speed']:.3f} m/s)" if ratio != ratio else "")
                  + f" | {c['zero_action_survival_s']:.2f} | {', '.join(failed) or '—'} |"
                  f"  <!-- raise {fe['raise_m']:.2f} m, stance height {fe['stance_height_m']:.2f} m, speed x"
                  f"{fe['speed_factor']:.2f}, {time.perf_counter() - t0:.1f} s -->")


def _vy(clip) -> float:
    from tiangou.sim.motion_table import resample

    return float(resample(clip, 0.02, trim_start_s=1.0)["command"][:, 1].mean())


if __name__ == "__main__":
    main()
