"""Benchmark of the simulated Go1: real-time factor, MPC solve time p50/p99, and the issue's checks per gait.

    .venv/bin/python bench/bench_go1_mpc.py [--seconds 8] [--gaits Trot ...] [--out FILE]

Prints, per gait (second half of each segment): min base height, max |roll|/|pitch|, mean forward
speed vs command, mean yaw rate vs command, measured duty factors and touchdown phases vs the definition.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from tiangou.config import load_config
from tiangou.go1 import Fell, simulate_go1
from tiangou.go1.log_file import run_summary, write_go1_log
from tiangou.motion import log_to_clip
from tiangou.motion.gait_stats import gait_schedules, phase_error
from tiangou.transforms import rpy_of


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=None, help="seconds per gait (default: conf/gaits.yaml)")
    ap.add_argument("--gaits", nargs="*", default=None)
    ap.add_argument("--out", default=None, help="also write the log here")
    args = ap.parse_args()
    cfg = load_config().gaits
    try:
        df = simulate_go1(args.gaits, args.seconds, cfg)
    except Fell as exc:
        print("FELL:", exc.args[0])
        df = exc.args[1]
    if args.out:
        write_go1_log(df, args.out)
    s = run_summary(df)
    print(json.dumps({k: v for k, v in s.items() if k != "segments"}))
    rpy = rpy_of(df[["imu_qx", "imu_qy", "imu_qz", "imu_qw"]].to_numpy())
    stats = gait_schedules(log_to_clip(df), skip=1.0)
    print(f"{'gait':14s} {'zmin':>6s} {'|roll|':>6s} {'|pitch|':>7s} {'v':>6s} {'v_cmd':>6s} {'wz':>6s} {'wz_cmd':>6s}  duty (FR FL RR RL) / phase err max")
    for name in dict.fromkeys(df["gait"]):
        m = (df["gait"] == name).to_numpy()
        idx = np.flatnonzero(m)
        half = idx[len(idx) // 2:]
        yaw = rpy[half, 2]
        v = float(np.mean(df["base_vx"].to_numpy()[half] * np.cos(yaw) + df["base_vy"].to_numpy()[half] * np.sin(yaw)))
        wz = float(np.mean(df["gyro_z"].to_numpy()[half]))
        spec = cfg.gaits.get(name)
        got = stats[name]
        perr = None
        if spec is not None and spec.duty < 1 and got["offsets"]:
            planned = [(o - spec.offsets[0]) % 1.0 for o in spec.offsets]
            perr = max(phase_error(a, b) for a, b in zip(got["offsets"], planned, strict=True))
        print(f"{name:14s} {df['base_z'][m].min():6.3f} {np.abs(rpy[m, 0]).max():6.3f} {np.abs(rpy[m, 1]).max():7.3f} "
              f"{v:6.3f} {df['cmd_vx'].to_numpy()[idx[-1]]:6.2f} {wz:6.3f} {df['cmd_yaw_rate'].to_numpy()[idx[-1]]:6.2f}  "
              f"{' '.join(f'{d:.2f}' for d in got['duty'])} (def {spec.duty if spec else 1.0}) / "
              f"{'—' if perr is None else f'{perr:.3f}'}")


if __name__ == "__main__":
    main()
