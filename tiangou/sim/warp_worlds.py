"""The MuJoCo model of :mod:`tiangou.sim.mujoco_worlds` on a GPU: MuJoCo Warp, every world in one batch.

The same ``MjModel`` (:func:`~tiangou.sim.mujoco_worlds.build_model`: URDF, free base, ground plane,
PD position actuators, the same contact choices) is put on the Warp device with ``nworld = n``;
one :meth:`step` launches ``substeps`` batched ``mujoco_warp.step`` calls (captured once as a CUDA
graph on a GPU), so the per-step cost does not grow with the number of worlds until the device is
full. Friction and base mass are per-world rows of the model (domain randomisation, payload).

Host mirrors of the state are read after each control step (:meth:`read_state`, one download per
array for the whole batch); resets edit the mirrors and upload them once before the next step or
read. Warp computes in float32.

``env.mujoco.warp_device`` picks the device (``cuda`` by default). Without a CUDA device the
constructor raises a :class:`~tiangou.errors.ConfigError` that says so; ``warp_device: cpu`` runs
the same kernels on Warp's CPU backend (slow, minutes of kernel compilation the first time: for
checking the path on a machine without a GPU, which is how the test suite checks it).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tiangou.errors import ConfigError
from tiangou.robots.spec import RobotSpec
from tiangou.sim.mujoco_worlds import MujocoModelWorlds, fill_state, free_base
from tiangou.transforms import quat_to_matrix

INSTALL_HINT = "pip install -c requirements.lock 'mujoco-warp' (or make setup EXTRAS=dev,warp)"


def warp_available(device: str = "cuda") -> tuple[bool, str]:
    """Whether MuJoCo Warp can run on ``device`` here, and why not."""
    try:
        import mujoco_warp  # noqa: F401
        import warp as wp
    except ImportError:
        return False, f"env.backend=mujoco_warp needs the mujoco-warp package: {INSTALL_HINT}"
    wp.config.quiet = True  # type: ignore[attr-defined]  # warp's stubs lack its config module's settings
    wp.init()
    names = [str(d) for d in wp.get_devices()]
    if device.startswith("cuda") and not wp.is_cuda_available():
        return False, (f"env.backend=mujoco_warp: Warp finds no CUDA device on this machine (devices: {', '.join(names)}); "
                       "use env.backend=mujoco on a CPU, or env.mujoco.warp_device=cpu to check the GPU path slowly")
    if not device.startswith("cuda") and device not in names:
        return False, f"env.mujoco.warp_device: no Warp device {device!r} (devices: {', '.join(names)})"
    return True, ""


class WarpWorlds(MujocoModelWorlds):
    """``n`` worlds in one MuJoCo Warp batch; the attributes and methods of
    :class:`tiangou.sim.worlds.BulletWorlds`."""

    backend = "mujoco_warp"

    def __init__(self, spec: RobotSpec, n: int, sim_dt: float, kp: float, kd: float, torque_limit: np.ndarray,
                 options: Any = None):
        from tiangou.sim.config import MujocoConfig

        o = options or MujocoConfig()
        ok, why = warp_available(o.warp_device)
        if not ok:
            raise ConfigError(why)
        import mujoco
        import mujoco_warp as mjw
        import warp as wp

        self._wp, self._mjw = wp, mjw
        self.device = wp.get_device(o.warp_device)
        mjm = self._init_model(spec, n, sim_dt, kp, kd, torque_limit, o)
        mjd = mujoco.MjData(mjm)
        mjd.qpos[2] = 1.0
        mujoco.mj_forward(mjm, mjd)
        with wp.ScopedDevice(self.device):
            self.m = mjw.put_model(mjm)
            # per-world rows of the parameters that randomisation and payload change
            self._friction_h = np.tile(mjm.geom_friction[None].astype(np.float32), (n, 1, 1))
            self._mass_h = np.tile(mjm.body_mass[None].astype(np.float32), (n, 1))
            self.m.geom_friction = wp.array(self._friction_h, dtype=wp.vec3)
            self.m.body_mass = wp.array(self._mass_h, dtype=float)
            ncon = 16 * max(1, mjm.ngeom)
            self.d = mjw.put_data(mjm, mjd, nworld=n, nconmax=ncon, njmax=4 * ncon)
        self._model_dirty = False
        self._qpos = np.tile(mjd.qpos[None], (n, 1)).astype(np.float64)
        self._qvel = np.zeros((n, mjm.nv))
        self._xfrc = np.zeros((n, mjm.nbody, 6), dtype=np.float32)
        self._pushed = False
        self._host_valid, self._state_dirty = True, False
        self._graphs: dict[int, Any] = {}

    # -- configuration ---------------------------------------------------------------------------
    def set_dynamics(self, i: int, friction: float, base_mass: float) -> None:
        """Ground/foot friction (the contact's is friction², as under Bullet) and base mass [kg] of world ``i``."""
        self._friction_h[i, self._floor, 0] = float(friction) * float(friction)
        self._mass_h[i, self._base] = float(base_mass)
        self.base_mass[i] = base_mass
        self.friction[i] = friction
        self._model_dirty = True

    def ground_friction(self, i: int) -> float:
        self._sync_model()
        return float(self.m.geom_friction.numpy()[i, self._floor, 0])

    def simulated_base_mass(self, i: int) -> float:
        self._sync_model()
        return float(self.m.body_mass.numpy()[i, self._base])

    def _sync_model(self) -> None:
        if self._model_dirty:
            self.m.geom_friction.assign(self._friction_h)
            self.m.body_mass.assign(self._mass_h)
            self._model_dirty = False

    def _download(self) -> None:
        if not self._host_valid:
            self._qpos[:] = self.d.qpos.numpy()
            self._qvel[:] = self.d.qvel.numpy()
            self._host_valid = True

    def _upload(self) -> None:
        self._sync_model()
        if self._state_dirty:
            self.d.qpos.assign(self._qpos.astype(np.float32))
            self.d.qvel.assign(self._qvel.astype(np.float32))
            with self._wp.ScopedDevice(self.device):
                self._mjw.forward(self.m, self.d)  # contacts and actuator forces of the new states
            self._state_dirty = False

    def reset(self, i: int, q, dq, pos, quat, lin_vel, ang_vel) -> None:
        self._download()
        self._qpos[i, self._qadr] = q
        self._qvel[i, self._dadr] = dq
        self.set_base_state(i, pos, quat, lin_vel, ang_vel)

    def set_base_state(self, i: int, pos, quat, lin_vel=None, ang_vel=None) -> None:
        self._download()
        self._qpos[i, 0:3] = pos
        self._qpos[i, 3:7], local = free_base(quat, ang_vel)
        if lin_vel is not None:
            self._qvel[i, 0:3] = lin_vel
        if local is not None:
            self._qvel[i, 3:6] = local
        self._state_dirty = True

    # -- stepping --------------------------------------------------------------------------------
    def _steps(self, k: int) -> None:
        wp, mjw = self._wp, self._mjw
        with wp.ScopedDevice(self.device):
            if not self.device.is_cuda:
                for _ in range(k):
                    mjw.step(self.m, self.d)
                return
            if k not in self._graphs:
                with wp.ScopedCapture() as cap:
                    for _ in range(k):
                        mjw.step(self.m, self.d)
                self._graphs[k] = cap.graph
            wp.capture_launch(self._graphs[k])

    def step(self, target: np.ndarray, substeps: int, previous: np.ndarray | None = None,
             delay: np.ndarray | None = None) -> None:
        self._upload()
        if not self.pd:
            self._python_pd(target, substeps, previous, delay)
            return
        target = np.asarray(target, dtype=np.float32)
        if delay is None or not np.any(delay):
            self.d.ctrl.assign(target)
            self._steps(substeps)
        else:  # latency: each world aims at its previous target for its first delay[i] steps
            assert previous is not None, "a delay needs the previous target"
            for k in range(substeps):
                self.d.ctrl.assign(np.where((k < delay)[:, None], previous, target).astype(np.float32))
                self._steps(1)
        self._after_step()

    def step_torque(self, tau: np.ndarray) -> None:
        if self.pd:
            raise RuntimeError("step_torque needs worlds built with kp = kd = 0 (motor actuators)")
        self._upload()
        np.clip(tau, -self.torque_limit, self.torque_limit, out=self.tau)
        self.d.ctrl.assign(self.tau.astype(np.float32))
        self._steps(1)
        self._after_step()

    def _after_step(self) -> None:
        self._host_valid = False
        if self._pushed:
            self._xfrc[:] = 0.0
            self.d.xfrc_applied.assign(self._xfrc)
            self._pushed = False

    def push_base(self, i: int, force, point) -> None:
        self._upload()
        force = np.asarray(force, dtype=float)
        com = self.d.xipos.numpy()[i, self._base]
        self._xfrc[i, self._base, :3] = force
        self._xfrc[i, self._base, 3:] = np.cross(np.asarray(point, dtype=float) - com, force)
        self.d.xfrc_applied.assign(self._xfrc)
        self._pushed = True

    def read_joints(self) -> None:
        self._upload()
        self._download()
        self.q[:] = self._qpos[:, self._qadr]
        self.dq[:] = self._qvel[:, self._dadr]

    def read_state(self) -> None:
        self._upload()
        self._download()
        qpos, qvel = self._qpos, self._qvel
        if self.pd:
            self.tau[:] = self.d.actuator_force.numpy()
        self.foot_contact[:] = False
        self.other_contact[:] = False
        nacon = int(self.d.nacon.numpy()[0])
        if nacon:
            g = self.d.contact.geom.numpy()[:nacon]
            world = self.d.contact.worldid.numpy()[:nacon]
            floor = self._floor
            with_floor = (g == floor).any(axis=1)
            robot = np.where(g[:, 0] == floor, g[:, 1], g[:, 0])[with_floor]
            world = world[with_floor]
            cls = self._geom_class[robot]
            feet = cls < 4
            self.foot_contact[world[feet], cls[feet]] = True
            self.other_contact[world[cls == 4]] = True
        self.rot[:] = quat_to_matrix(qpos[:, [4, 5, 6, 3]])
        fill_state(self.state, qpos, qvel, self._qadr, self._dadr, self.rot)

    def close(self) -> None:
        self._graphs.clear()
