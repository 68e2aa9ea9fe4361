"""What the reward pays for not walking: Eq. 13 (with and without the size normalisation) and the command
blend, for a robot whose joints track perfectly while its root lags or stands still.

    .venv/bin/python bench/bench_reward.py [--weight 0.5] [--preset command]

Rows: the state (perfect joints) and what it misses; columns: the reward per step as a share of the
best (1.0), under each reading. Kernels and scales are the env section's (tiangou/sim/reward.py).
"""

from __future__ import annotations

import argparse

import numpy as np

from tiangou.config import load_config
from tiangou.robots.spec import load_robot
from tiangou.sim.batch import body_length
from tiangou.sim.reward import ImitationReward, command_kernel, size_scale

CASES = [  # name, root lag [m], planar velocity missing [m/s], yaw rate missing [rad/s], command
    ("at the reference", 0.0, 0.0, 0.0, (0.9, 0.0, 0.0)),
    ("trot in place, 0.3 m behind (the agent's leash)", 0.3, 0.9, 0.0, (0.9, 0.0, 0.0)),
    ("trot in place, 0.6 m behind (termination)", 0.6, 0.9, 0.0, (0.9, 0.0, 0.0)),
    ("half speed, 0.3 m behind", 0.3, 0.45, 0.0, (0.9, 0.0, 0.0)),
    ("no turn under 1 rad/s, 0.5 rad behind", 0.0, 0.0, 1.0, (0.0, 0.0, 1.0)),
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default=None)
    ap.add_argument("--weight", type=float, default=None, help="λ of the command blend (default: the preset's, or 0.5)")
    args = ap.parse_args()
    env = load_config(args.preset, []).env
    cc = env.reward.command
    lam = args.weight if args.weight is not None else (cc.weight or 0.5)
    blength = body_length(load_robot(env.robot))
    readings = {"Eq. 13, size-normalised": ImitationReward(env.reward, size_scale(env.reward, blength)),
                "Eq. 13, not normalised": ImitationReward(env.reward, 1.0)}
    print(f"body length {blength:.3f} m, size scale s = {size_scale(env.reward, blength):.3f}; command blend λ = {lam}")
    header = ["state (joints perfect)", *readings, "(1-λ) Eq.13n + λ command"]
    print(" | ".join(header))
    for name, lag, dv, dw, cmd in CASES:
        ref = np.zeros((1, 37))
        ref[0, 27:31] = [0, 0, 0, 1]
        ref[0, 31], ref[0, 36] = cmd[0], cmd[2]
        state = ref.copy()
        state[0, 24] -= lag
        state[0, 31] -= dv
        state[0, 36] -= dw
        if dw:  # a turn missed for 0.5 s: the heading lags by half the rate
            a = 0.5 * dw / 2
            state[0, 27:31] = [0, 0, -np.sin(a), np.cos(a)]
        values = [float(r(state, ref)[0][0, 0]) for r in readings.values()]
        task = float(command_kernel(cc, np.array([cmd]), state[:, 31:33], state[:, 36])[0])
        values.append((1 - lam) * values[0] + lam * task)
        print(" | ".join([name, *(f"{v:.3f}" for v in values)]))


if __name__ == "__main__":
    main()
