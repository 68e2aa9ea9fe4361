"""Control steps per second of the imitation env on PyBullet and on MuJoCo, side by side (prints figures).

The raw loop is the floor any env on this simulator pays: the same Tiangou URDF in one DIRECT
client, the same 10 physics steps per control step, the same Python PD (joint states read once
per physics step, torque clamped, TORQUE_CONTROL) and the same state reads per control step
(joint states, base pose, base velocity, the robot's contact points with the ground). Everything
else the env does — reference lookup, the Eq. 13 reward, observations, termination checks,
resets, and for the vectorised env torch/TensorDict conversion — is the overhead measured.

The raw MuJoCo loop is the same for the MuJoCo backend: the same URDF compiled by
:func:`tiangou.sim.mujoco_worlds.build_model` (PD in position actuators), one
``mj_step(..., nstep=10)`` per control step, then the state reads (qpos, qvel, contacts).

Both backends run at the same physics rate (``env.sim_dt``) on the same URDF, in the same run.
All configurations hold Tiangou standing (a static reference, zero actions), so the physics is the same work.
Rates are per CPU second of the processes doing the work (``time.process_time``, workers'
included), i.e. per core, so other load on a shared machine does not skew the ratios; the
worker rows also give wall-clock steps per second.

    .venv/bin/python bench/bench_env.py            # ~2 minutes
    .venv/bin/python bench/bench_env.py --steps 3000 --repeats 5
    .venv/bin/python bench/bench_env.py --backends mujoco --threads 2
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pybullet as pb

from tiangou.robots import Kinematics, load_robot
from tiangou.robots.pybullet_model import BulletRobot, new_client
from tiangou.robots.stand import hold_targets
from tiangou.sim.config import EnvConfig
from tiangou.sim.reference import synthetic_trot_clip


def _pd(spec, cfg: EnvConfig) -> tuple[float, float, np.ndarray]:
    """The env's kp, kd and torque clamp (12,), the robot's where the env leaves them null."""
    kp = cfg.kp or spec.kp
    kd = cfg.kd if cfg.kd is not None else spec.kd
    return kp, kd, np.broadcast_to(cfg.torque_limit if cfg.torque_limit is not None else spec.torque_limits, (12,))


def raw_loop(spec, cfg: EnvConfig, steps: int) -> float:
    """Control steps per second of the bare simulator loop (see module docstring)."""
    client = new_client(timestep=cfg.sim_dt)
    plane = 0  # new_client loads the plane first
    height = Kinematics(spec).standing_height()
    robot = BulletRobot(spec, client, base_pos=(0, 0, height))
    robot.reset(spec.default_q, (0, 0, height))
    robot.enable_torque_control()
    mass = sum(pb.getDynamicsInfo(robot.id, j, physicsClientId=client)[0] for j in range(-1, 22))
    target = hold_targets(spec, mass)[None, :]
    kp, kd, lim = _pd(spec, cfg)
    rid, joints = robot.id, robot.joints.tolist()
    q, dq, tau = np.zeros((1, 12)), np.zeros((1, 12)), np.zeros((1, 12))
    start = time.process_time()
    for _ in range(steps):
        for _ in range(cfg.substeps):
            st = pb.getJointStates(rid, joints, physicsClientId=client)
            q[0] = [s[0] for s in st]
            dq[0] = [s[1] for s in st]
            np.clip(kp * (target - q) - kd * dq, -lim, lim, out=tau)
            pb.setJointMotorControlArray(rid, joints, pb.TORQUE_CONTROL, forces=tau[0].tolist(), physicsClientId=client)
            pb.stepSimulation(physicsClientId=client)
        st = pb.getJointStates(rid, joints, physicsClientId=client)
        q[0] = [s[0] for s in st]
        dq[0] = [s[1] for s in st]
        pb.getBasePositionAndOrientation(rid, physicsClientId=client)
        pb.getBaseVelocity(rid, physicsClientId=client)
        pb.getContactPoints(rid, plane, physicsClientId=client)
    rate = steps / (time.process_time() - start)
    pb.disconnect(client)
    return rate


def raw_mujoco_loop(spec, cfg: EnvConfig, steps: int) -> float:
    """Control steps per second of the bare MuJoCo loop (see module docstring)."""
    import mujoco

    from tiangou.sim.mujoco_worlds import build_model

    kp, kd, lim = _pd(spec, cfg)
    m = build_model(spec, cfg.sim_dt, kp, kd, lim, cfg.mujoco)
    d = mujoco.MjData(m)
    height = Kinematics(spec).standing_height()
    qadr = [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in spec.joint_names]
    d.qpos[0:3], d.qpos[3:7] = (0, 0, height), (1, 0, 0, 0)
    d.qpos[qadr] = spec.default_q
    d.ctrl[:] = hold_targets(spec, float(m.body_subtreemass[1]))
    mujoco.mj_forward(m, d)
    start = time.process_time()
    for _ in range(steps):
        mujoco.mj_step(m, d, nstep=cfg.substeps)
        d.qpos.copy(), d.qvel.copy(), d.contact.geom.copy()
    return steps / (time.process_time() - start)


def gym_env(spec, cfg: EnvConfig, clip, steps: int) -> float:
    """Control steps per second of :class:`TiangouImitationEnv` (one env, resets included)."""
    from tiangou.sim.env import TiangouImitationEnv

    env = TiangouImitationEnv([clip], cfg, spec, seed=0)
    env.reset(seed=0)
    action = np.zeros(12, dtype=np.float32)
    start = time.process_time()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(action)
        if term or trunc:
            env.reset()
    rate = steps / (time.process_time() - start)
    env.close()
    return rate


def vec_env(spec, cfg: EnvConfig, clip, num_envs: int, workers: int, steps: int) -> float:
    """Environment steps per second (all envs together) of :class:`TiangouVecEnv`."""
    import torch

    from tiangou.sim.vec_env import TiangouVecEnv

    env = TiangouVecEnv([clip], num_envs, cfg, workers=workers, seed=0, spec=spec)
    actions = torch.zeros(num_envs, 12)
    env.step(actions)
    start, wall, workers_cpu = time.process_time(), time.perf_counter(), env.worker_cpu_seconds()
    for _ in range(steps):
        env.step(actions)
    cpu = time.process_time() - start + env.worker_cpu_seconds() - workers_cpu
    rate, wall_rate = steps * num_envs / cpu, steps * num_envs / (time.perf_counter() - wall)
    env.close()
    return rate, wall_rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1500, help="control steps per measurement (per env)")
    parser.add_argument("--repeats", type=int, default=3, help="rounds; each configuration reports its best")
    parser.add_argument("--backends", default="pybullet,mujoco", help="comma-separated (env.backend values)")
    parser.add_argument("--threads", type=int, default=2, help="MuJoCo threads of the threaded rows (env.mujoco.threads)")
    args = parser.parse_args()
    spec = load_robot("tiangou")
    base = EnvConfig()
    stand = synthetic_trot_clip(spec, seconds=base.episode_seconds + 1, fps=50.0, speed=0.0, lift=0.0)
    n = args.steps
    backends = args.backends.split(",")
    rows: dict[str, dict[str, tuple[float, float | None]]] = {}
    configs = []
    for b in backends:
        cfg = base.model_copy(update={"backend": b})
        raw = raw_loop if b == "pybullet" else raw_mujoco_loop
        configs.append(("raw simulator loop (1 robot)", b, lambda raw=raw, cfg=cfg: (raw(spec, cfg, n), None)))
        configs.append(("TiangouImitationEnv (gymnasium, 1 env)", b, lambda cfg=cfg: (gym_env(spec, cfg, stand, n), None)))
        for k in (1, 8, 32):
            configs.append((f"TiangouVecEnv {k} envs, in-process", b,
                            lambda k=k, cfg=cfg: vec_env(spec, cfg, stand, k, 1, max(50, n // k))))
        if b != "pybullet":
            thr = cfg.model_copy(update={"mujoco": cfg.mujoco.model_copy(update={"threads": args.threads})})
            for k in (8, 32):
                configs.append((f"TiangouVecEnv {k} envs, in-process, {args.threads} threads", b,
                                lambda k=k, thr=thr: vec_env(spec, thr, stand, k, 1, max(50, n // k))))
        for k in (8, 32):
            configs.append((f"TiangouVecEnv {k} envs, 2 worker processes", b,
                            lambda k=k, cfg=cfg: vec_env(spec, cfg, stand, k, 2, max(50, n // k))))
    # rounds interleave the configurations and backends, so drifting load on a shared machine hits all alike
    results: dict[tuple[str, str], list[tuple[float, float | None]]] = {(c, b): [] for c, b, _ in configs}
    for _ in range(args.repeats):
        for name, b, fn in configs:
            results[(name, b)].append(fn())
    for (name, b), r in results.items():
        rows.setdefault(name, {})[b] = max(r, key=lambda x: x[0])
    print(f"robot tiangou, same URDF, {base.substeps} physics steps of {base.sim_dt * 1e3:.0f} ms per control step, "
          f"best of {args.repeats} interleaved rounds of {n} control steps; steps/s per CPU second (per core), "
          "wall steps/s in brackets")
    ref = backends[0]
    head = f"{'configuration':<48}" + "".join(f"{b + ' /core':>18}" for b in backends)
    if len(backends) > 1:
        head += "".join(f"{b + '/' + ref:>16}" for b in backends[1:])
    print(head)
    env_rate = rows.get("TiangouImitationEnv (gymnasium, 1 env)", {})
    for name, per in rows.items():
        line = f"{name:<48}"
        for b in backends:
            if b in per:
                rate, wall = per[b]
                line += f"{rate:>10.0f}" + (f" [{wall:>5.0f}]" if wall else " " * 8)
            else:
                line += f"{'—':>18}"
        for b in backends[1:]:
            if b in per and ref in per:
                line += f"{per[b][0] / per[ref][0]:>15.2f}x"
            elif b in per and ref in env_rate:  # threaded rows have no PyBullet twin: against the PyBullet env
                line += f"{per[b][0] / env_rate[ref][0]:>12.2f}x env"
        print(line)
    if ref in env_rate:
        for b in backends[1:]:
            if b in env_rate:
                print(f"{b} gymnasium env / {ref} gymnasium env: {env_rate[b][0] / env_rate[ref][0]:.2f}x per core (goal: >= 3x)")


if __name__ == "__main__":
    main()
