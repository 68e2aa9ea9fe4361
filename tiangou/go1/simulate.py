"""Run the gait programme on the simulated Go1 and write a Go1 log (schema: :mod:`tiangou.motion.go1_log`)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from tiangou.config import Config, load_config
from tiangou.errors import Fell  # re-exported: a TiangouError, so the CLI prints a fall without a traceback
from tiangou.go1.config import GaitsConfig
from tiangou.go1.controller import Go1Controller
from tiangou.go1.scheduler import GaitProgramme
from tiangou.go1.world import Go1World
from tiangou.motion import go1_log as S
from tiangou.robots import load_robot
from tiangou.transforms import quat_to_matrix, rpy_of

Progress = Callable[[float, float], None]


#: the fall test: base below this height [m], or |roll| or |pitch| above this [rad]
FALL_HEIGHT_M = 0.12
FALL_TILT_RAD = 1.0


def _gaits_config(config: Config | GaitsConfig | None) -> GaitsConfig:
    if config is None:
        return load_config().gaits
    if isinstance(config, GaitsConfig):
        return config
    return config.gaits


def simulate_go1(gaits: list[str] | None = None, seconds: float | None = None, config: Config | GaitsConfig | None = None,
                 progress: Progress | None = None, robot: str = "go1") -> pd.DataFrame:
    """Simulate the Go1 under convex MPC through ``gaits`` (default: the configured sequence).

    seconds: duration per gait [s] (default: each gait's own, from ``conf/gaits.yaml``), rounded up
    to whole gait cycles; a short settling Stand precedes the programme. progress(sim_t, total) is
    called about every 0.1 simulated seconds. Returns the log at ``physics.log_hz`` (one row per
    sample, columns :data:`tiangou.motion.go1_log.ALL`); ``df.attrs`` carries the MPC solve times
    [s], the wall time, the fall time (None if it did not fall) and the resolved settings.

    Raises :class:`~tiangou.errors.Fell` (gait, time, base height; the partial log as ``.log``)
    when the base drops below :data:`FALL_HEIGHT_M` or tilts past :data:`FALL_TILT_RAD`.
    """
    import time

    from threadpoolctl import threadpool_limits

    cfg = _gaits_config(config)
    spec = load_robot(robot)
    programme = GaitProgramme(cfg, gaits, seconds)
    hz = cfg.physics.hz
    world = Go1World(spec, hz, cfg.physics.friction, cfg.physics.contact_threshold)
    try:
        mass, inertia, com_offset = world.mass_and_inertia()
        ctrl = Go1Controller(spec, cfg, programme, mass, inertia, hz, com_offset)
        every = max(1, int(round(hz / cfg.physics.log_hz)))
        n_steps = int(round(programme.duration * hz))
        rows: list[list] = []
        forces = np.zeros(4)
        vel_prev = np.zeros(3)
        fell_at, fall_why = None, ""
        wall0 = time.perf_counter()
        limits = threadpool_limits(1)  # the QP's small matrices run slower on a shared multi-threaded BLAS
        for k in range(n_steps):
            t = k / hz
            st = world.state(forces)
            out = ctrl.step(t, st)
            if k % every == 0:
                acc_w = (st.vel - vel_prev) * hz + np.array([0.0, 0.0, 9.81])
                rot = quat_to_matrix(st.quat)
                x, y, z, w = st.quat
                rows.append([t, k, w, x, y, z, *(rot.T @ st.omega), *(rot.T @ acc_w), *st.q, *st.dq, *out.tau,
                             *forces, *st.pos, *st.vel, *out.feet_world.reshape(-1), *st.touching, out.gait,
                             *out.command])
                roll, pitch, _ = rpy_of(st.quat)
                if st.pos[2] < FALL_HEIGHT_M or abs(roll) > FALL_TILT_RAD or abs(pitch) > FALL_TILT_RAD:
                    fell_at, fall_height = t, float(st.pos[2])
                    fall_why = (f"base below {FALL_HEIGHT_M} m" if st.pos[2] < FALL_HEIGHT_M else
                                f"tilted: roll {roll:.2f} rad, pitch {pitch:.2f} rad (limit {FALL_TILT_RAD})")
                    break
            vel_prev = st.vel
            world.step(out.tau)
            forces = world.foot_forces()
            if progress is not None and k % int(0.1 * hz) == 0:
                progress(t, programme.duration)
        wall = time.perf_counter() - wall0
        limits.restore_original_limits()
    finally:
        world.close()
    if progress is not None:
        progress(programme.duration, programme.duration)
    df = pd.DataFrame(rows, columns=S.ALL)
    df["tick"] = df["tick"].astype("uint32")
    df[S.CONTACT] = df[S.CONTACT].astype(bool)
    df.attrs.update({"mpc_solve_s": list(ctrl.mpc.solve_times), "mpc_failures": ctrl.mpc.failures, "wall_s": wall,
                     "sim_s": len(rows) * every / hz, "fell_at": fell_at, "mass_kg": mass,
                     "segments": [(s.name, s.start, s.end) for s in programme.segments],
                     "physics_hz": hz, "log_hz": hz / every})
    if fell_at is not None:
        raise Fell(rows[-1][S.ALL.index("gait")], fell_at, fall_height, df, fall_why)
    return df
