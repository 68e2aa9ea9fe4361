"""Frames per second of IK and of CAR on the same clip for both IK backends (exact, genloco), CAR's cost over
its own IK backend (goal: within 1.1x), and the PyBullet IK residuals behind the solver.

Usage: .venv/bin/python bench/bench_retarget.py [SOURCE_CLIP.parquet] [--gait NAME] [--repeat N]

Without a source clip it uses a constructed 4 s Go1 trot (tiangou.retarget.reference_gait). It
prints, per variant, frames per second of the retargeting loop (root pose → assembled frame) and the
mean IK foot residual; then the residual of one reachable Tiangou pose under PyBullet's default
IK settings, under calculateInverseKinematics2 with limits and rest poses, and under the solver
used here (the figures cited in tiangou/retarget/ik.py).
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np
import pybullet as pb

from tiangou.motion.clip import MotionClip
from tiangou.retarget import RetargetConfig, retarget
from tiangou.retarget.config import IKConfig
from tiangou.retarget.ik import BulletIK
from tiangou.retarget.readings import apply_reading
from tiangou.retarget.reference_gait import reference_gait
from tiangou.robots import Kinematics, load_robot


def solver_residuals(spec) -> dict[str, float]:
    kin = Kinematics(spec)
    base, quat = np.array([0.0, 0.0, 0.5]), np.array([0.0, 0.0, 0.0, 1.0])
    q_true = spec.default_q + np.tile([0.1, 0.3, -0.4], 4)
    targets = kin.foot_positions(q_true, base, quat)[0]
    out = {}
    for name, cfg in (("pybullet defaults (20 it, 1e-4), per foot", IKConfig(max_iterations=20, residual_threshold=1e-4, refine=False)),
                      ("per foot null-space, 200 it, 1e-6", IKConfig(refine=False)),
                      ("per foot + IK2 refine (exact backend)", IKConfig()),
                      ("one IK2 call, GenLoco's (genloco backend)", IKConfig(backend="genloco"))):
        with BulletIK(spec, cfg) as ik:
            q = ik.solve(base, quat, targets, spec.default_q)
        out[name] = float(np.linalg.norm(kin.foot_positions(q, base, quat)[0] - targets, axis=1).max())
    with BulletIK(spec) as ik:  # IK2 with limits and rest poses, all feet at once
        pb.resetBasePositionAndOrientation(ik.body, base.tolist(), quat.tolist(), physicsClientId=ik.client)
        rest = np.zeros(len(ik.movable))
        rest[ik.leg_dofs] = spec.default_q
        ik._set(rest)
        sol = pb.calculateInverseKinematics2(
            ik.body, ik.feet, targets.tolist(), lowerLimits=ik.lower.tolist(), upperLimits=ik.upper.tolist(),
            jointRanges=(ik.upper - ik.lower).tolist(), restPoses=rest.tolist(), jointDamping=ik.damping,
            maxNumIterations=200, residualThreshold=1e-6, physicsClientId=ik.client)
        q = np.asarray(sol)[ik.leg_dofs]
    out["IK2 with limits + restPoses, 200 it"] = float(np.linalg.norm(kin.foot_positions(q, base, quat)[0] - targets, axis=1).max())
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source", nargs="?", help="A Go1 MotionClip parquet (default: a constructed trot).")
    ap.add_argument("--gait", default=None)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    go1, tiangou = load_robot("go1"), load_robot("tiangou")
    clip = MotionClip.load(args.source) if args.source else reference_gait(go1, "Trot", seconds=4.0, rate=100.0)
    if args.gait:
        clip = clip.select_gait(args.gait)
    print(f"clip: {len(clip)} frames at {clip.fps:.0f} Hz ({args.source or 'constructed Go1 trot'})")
    for backend, reading in (("exact", "platform"), ("genloco", "platform"), ("genloco", "paper_reading")):
        cfg = apply_reading(RetargetConfig(), reading).model_copy(deep=True)
        cfg.ik.backend = backend
        print(f"ik.backend={backend}, reading {reading}:")
        ms_of = {}
        for variant in ("ik", "car", "car-ws"):
            times, res = [], None
            for _ in range(args.repeat):
                res = retarget(clip, go1, tiangou, cfg, variant=variant)
                times.append(res.metrics["ms_per_frame"])
            ms = ms_of[variant] = statistics.median(times)
            print(f"  {variant:7s} {1000 / ms:7.1f} frames/s  ({ms:.3f} ms/frame, median of {args.repeat})  "
                  f"IK residual {np.linalg.norm(res.clip.foot_pos - res.targets, axis=-1).mean() * 1000:.3f} mm (after filtering)")
        ratio = ms_of["car"] / ms_of["ik"]
        print(f"  CAR / IK time per frame: {ratio:.2f}x (goal: within 1.1x) -> {'met' if ratio <= 1.1 else 'NOT met'}")
    print("IK residual on one reachable Tiangou pose (max over feet):")
    for name, r in solver_residuals(tiangou).items():
        print(f"  {name:45s} {r * 1000:9.4f} mm")


if __name__ == "__main__":
    main()
